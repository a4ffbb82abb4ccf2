"""Second tuning pass: commands and tilings for the best RVQ / SRV-Q / Q settings (base seed 1000).

Usage: python scripts/tune_navigation_2.py OUT.jsonl WORKERS
"""
import json, sys
from concurrent.futures import ProcessPoolExecutor
sys.path.insert(0, __import__("os").path.dirname(__file__))
from tune_navigation import job
if __name__ == "__main__":
    items = []
    for k in (4, 8):
        for til in (1, 3):
            items.append((f"rvq adv a0.3 b3 K{k} T{til}", {"agent": "rvq", "rvq": {"q_features": "fcmac", "reinforcement": "advantage", "srrv_alpha": 0.3, "srrv_beta": 3.0, "commands": k, "tilings": til}}))
            items.append((f"rvq adv a0.3 b3 refresh.05 K{k} T{til}", {"agent": "rvq", "rvq": {"q_features": "fcmac", "reinforcement": "advantage", "srrv_alpha": 0.3, "srrv_beta": 3.0, "r_max_refresh": 0.05, "commands": k, "tilings": til}}))
            items.append((f"srv adv a0.3 K{k} T{til}", {"agent": "srv", "srv": {"q_features": "fcmac", "reinforcement": "advantage", "srv_alpha": 0.3, "commands": k, "tilings": til}}))
            items.append((f"q{k} T{til}", {"agent": f"q{k}", "q": {"q_features": "fcmac", "tilings": til}}))
    for a in (0.1, 0.3):
        for b in (3.0, 10.0):
            for vi in (0.0, -1.0):
                items.append((f"rvq adv a{a} b{b} v{vi}", {"agent": "rvq", "rvq": {"q_features": "fcmac", "reinforcement": "advantage", "srrv_alpha": a, "srrv_beta": b, "v_init": vi}}))
    out = open(sys.argv[1], "w")
    with ProcessPoolExecutor(int(sys.argv[2])) as ex:
        for r in ex.map(job, items):
            out.write(json.dumps(r) + "\n"); out.flush()
