# q_d of the paper's Sect. 5.1 (docs/model.md §1), closed-form derivatives; 2 joints only.
kind: paper
