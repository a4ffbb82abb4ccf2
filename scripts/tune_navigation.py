"""The tuning sweep behind the navigation defaults (base seed 1000, kept apart from the reported seeds).

Usage: python scripts/tune_navigation.py OUT.jsonl WORKERS
"""
import itertools, json, sys, time
from concurrent.futures import ProcessPoolExecutor
from rvq.experiments.navigation import NavigationConfig
from rvq.experiments import navigation
from rvq.config import from_mapping, merge
import numpy as np

def job(item):
    name, data = item
    cfg = from_mapping(NavigationConfig, merge({"seeds": 20, "episodes": 1000, "base_seed": 1000}, data))
    s = navigation.run(cfg, None, workers=1, engine="fast", progress=False)
    f = s["final"]; per = s["final_per_seed"]
    steps = [v if v is not None else 500 for v in per["greedy_steps"]]
    return dict(name=name, greedy=f["greedy_success"], plain=f["greedy_plain_success"], eps=f["epsilon_success"],
                steps=f["greedy_steps"]["median"], steps_capped_mean=float(np.mean(steps)),
                ratio=f["greedy_path_ratio"]["median"], first=s["first_success_median"])

if __name__ == "__main__":
    items = [("q4 fcmac", {"agent": "q4", "q": {"q_features": "fcmac"}}), ("q4 cell", {"agent": "q4"}),
             ("q8 fcmac", {"agent": "q8", "q": {"q_features": "fcmac"}})]
    for rs in ("paper", "td", "advantage"):
        for a in (0.03, 0.1, 0.3):
            for sm in (0.05, 0.1):
                items.append((f"srv {rs} a{a} smin{sm}", {"agent": "srv", "srv": {"q_features": "fcmac", "reinforcement": rs, "srv_alpha": a, "sigma_min": sm}}))
    for rs in ("paper", "td", "advantage"):
        for rem in ({}, {"r_max_decay": 0.05}, {"r_max_refresh": 0.05}, {"r_max_refresh": 0.2}):
            for a in (0.3, 1.0, 3.0):
                for b in (0.3, 1.0, 3.0):
                    items.append((f"rvq {rs} {rem} a{a} b{b}", {"agent": "rvq", "rvq": {"q_features": "fcmac", "reinforcement": rs, "srrv_alpha": a, "srrv_beta": b, **rem}}))
    out = open(sys.argv[1], "w")
    with ProcessPoolExecutor(int(sys.argv[2])) as ex:
        for r in ex.map(job, items):
            out.write(json.dumps(r) + "\n"); out.flush()
