# q_d of the paper's Sect. 5.1 (SPEC §1), closed-form derivatives.
kind: paper
