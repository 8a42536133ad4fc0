"""Kernels: the one place the parts meet (kind switches, fused step loop, batch driver)."""
