# The paper's q_d (Sect. 5.1, SPEC §1); 2 joints only.
kind: paper
