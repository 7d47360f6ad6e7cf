"""Slab reflectance/transmittance references for tests/slab.rs, by adding-doubling.

Uses iadpython (pip install iadpython scipy): an index-matched slab (n = 1 everywhere), collimated
normal incidence, Henyey-Greenstein phase function. Prints total reflectance R (all reflected
flux; there is no specular part when indices match) and total transmittance T (unscattered
e^-tau included) for each case at 16, 24 and 32 quadrature points, so the convergence is visible.
"""
import iadpython as iad

CASES = [(2.0, 0.9, 0.75), (1.0, 0.5, 0.0), (4.0, 0.99, 0.9), (0.5, 0.8, -0.5), (8.0, 0.95, 0.5)]

for tau, a, g in CASES:
    for n in (16, 24, 32):
        s = iad.Sample(a=a, b=tau, g=g, n=1.0, n_above=1.0, n_below=1.0, quad_pts=n)
        r, t, _, _ = s.rt()
        print(f"tau={tau} albedo={a} g={g} quad={n}: R={r:.6f} T={t:.6f}")
