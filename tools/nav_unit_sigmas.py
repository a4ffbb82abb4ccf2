"""sigma and |mu| of the SRRV units of `rvq train navigation --agent rvq` folders, over every unit ever tried.

Usage: python tools/nav_unit_sigmas.py FOLDER [FOLDER ...]
"""
import sys
from pathlib import Path
import numpy as np
from rvq.units.srrv import srrv_sigma
for folder in sys.argv[1:]:
    sig, mus = [], []
    for f in sorted(Path(folder, "agents").glob("seed_*.npz")):
        z = np.load(f)
        r = z["array_srrv_r_max"]; tried = np.isfinite(r)
        v = z["array_srrv_v"][..., 0][tried]; mu = z["array_srrv_mu"][..., 0][tried]
        sig += [srrv_sigma(x) for x in v]; mus += list(np.abs(mu))
    sig, mus = np.array(sig), np.array(mus)
    print(f"{folder}: units tried {len(sig)}, sigma median {np.median(sig):.3f}, share sigma>=0.99 {np.mean(sig>=0.99):.2f}, "
          f"share sigma<=0.05 {np.mean(sig<=0.05):.2f}; |mu| median {np.median(mus):.3f}, share |mu|>=0.99 {np.mean(mus>=0.99):.2f}")
