"""How strong are the Cycles cross-check gates? Scales Dial's images by a bias and reports the gates (see tests/test_cycles.py)."""
import pathlib
import sys, math, statistics, numpy as np, bpy
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "tests"))
import test_cycles as t, cycles_reference as cr
for name, size, dp, cs in [("cornell_box",64,256,256),("cornell_spheres",64,512,512),("lights_room",64,512,512)]:
    sc=t.open_scene(name,size)
    d=[t.render_dial(dp,s,size) for s in (11,12)]; c=[cr.render_cycles(sc,cs,s,12) for s in (11,12)]
    for bias in [1.0,1.005,1.01,1.02]:
        z,_,_=cr.block_z_scores([x*bias for x in d],c,8)
        zmax=statistics.NormalDist().inv_cdf(1-1e-3/(2*z.size))
        print("POWER",name,bias,"max|z| %.2f (gate %.2f) mean z %.3f (gate %.3f)"%(np.abs(z).max(),zmax,z.mean(),4/math.sqrt(z.shape[0]*z.shape[1])))
