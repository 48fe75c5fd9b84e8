#!/usr/bin/env python3
"""The granular jet impact from Python: a jet of 20 grain diameters on a
square target of half its width, run to a steady state; prints Psi0 and
A - B and writes a VTK snapshot of the grains at the end (DIR, default .)."""
import os
import sys

import granjet

out = sys.argv[1] if len(sys.argv) > 1 else "."
imp = granjet.Impact(dj=20, chi=0.5, rule="stick", mu=0.5, seed=1)
cone = imp.run()["cone"]                     # the content of results.json
print("Psi0 = %.2f +- %.2f deg, A - B = %.4f +- %.4f" % (
    cone["psi0_deg_mean"], cone["psi0_deg_std"], cone["a_minus_b_mean"], cone["a_minus_b_std"]))
imp.grains.write_vtp(os.path.join(out, "jet_impact.vtp"))   # open it in ParaView
