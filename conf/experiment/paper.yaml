# @package _global_
# The paper's whole Section 5 in one go (the README's first command):
#   aofstsm experiment=paper
# runs fig2_beta, figs3_5_clean, figs6_8_noise, ..., the claims, and writes their Parquet
# results, figures (PNG + PDF), the metrics table (Parquet + Markdown) and REPORT.md.
# The robustness sweep and the stability maps (2064 runs with their seeds, against the paper's
# 740) are studies of their own: aofstsm experiment=robustness, aofstsm experiment=stability;
# python experiments/paper.py runs both after the paper and puts their sections in the README.
# As a --multirun it is the grid covering all of them (24 jobs).
study:
  name: paper
  title: "AOFSTSM paper, Section 5, reproduced"
  report: true
  include: [fig2_beta, figs3_5_clean, figs6_8_noise, fig2_beta_matched, figs3_5_matched,
            figs6_8_matched, interpretations, claim1_search, claim2_search, puma560, claims]
hydra:
  sweeper:
    params:
      controller: aofstsm,fonftsm
      observer: state,output
      noise: none,paper
      controller.beta: 0.1,0.5,0.99
