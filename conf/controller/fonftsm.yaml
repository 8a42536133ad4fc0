# Comparison controller "FONFTSM (Ahmed et al. 2018b)": the paper prints none of it; this is
# docs/model.md §6's reconstruction (TDE + fractional nonsingular fast terminal surface + adaptive
# reaching gain). "Parameters selected as same as the proposed method": k1_bar, k2_bar, beta, N
# as AOFSTSM; K1 = k1; K2_hat(0) = k2; gamma2 = nu and mu = gamma when null.
defaults:
  - aofstsm
  - _self_
kind: fonftsm
gamma1: 1.5
gamma2: null
rho: 0.5
mu: null
