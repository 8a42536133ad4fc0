# q_d of the paper's Sect. 5.1 (SPEC §1), closed-form derivatives; 2 joints only.
kind: paper
