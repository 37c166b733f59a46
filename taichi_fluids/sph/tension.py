"""Interface tension from smoothed colour fields (Solenthaler & Pajarola 2008;
REFERENCES §2), one colour per fluid.

For fluid k, c^k_j = 1 on its particles and 0 elsewhere, V_j the particle volume
(1/δ_j, or m_j/ρ_j for the standard formulations):
  ⟨c^k⟩_i = Σ_j V_j c^k_j W_ij / Σ_j V_j W_ij,
  n^k_i = Σ_j V_j (⟨c^k⟩_j - ⟨c^k⟩_i) ∇W_ij,
  κ^k_i = -Σ_j V_j (n̂^k_j - n̂^k_i)·∇W_ij / Σ_j V_j W_ij,
and the force on i is V_i Σ_k (Σ_k/2) κ^k n^k where |n^k| exceeds THRESHOLD/h.
The unnormalised n^k is the surface delta, so σ comes out in physical units;
with spreading coefficients Σ_k (σ_ij = (Σ_i + Σ_j)/2, ``physics``) two fluids
give σκn and three give each pair its own tension.
"""
THRESHOLD = 0.01
