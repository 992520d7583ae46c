"""Times the pedestrian update of the authors' environment in Python: per environment step,
SocialGroupNav's CentralizedSocialForce builds a fresh pysocialforce.Simulator from the
preferred velocities and steps it once (10 pedestrians in one group plus the robot, the
recorded single_10 scene). The Rust counterpart is the `paper/n10/single/x1` case of
`cargo xtask bench crowdnav` (docs/perf.md).

Usage (a venv with pysocialforce==1.1.2, numba, scipy, toml):
  python xtask/python/time_socialgroupnav.py
"""
import json, time, statistics, logging
import numpy as np, pysocialforce as psf
logging.getLogger().setLevel(logging.WARNING)
for h in list(logging.getLogger().handlers): logging.getLogger().removeHandler(h)
d = json.load(open('crates/crowdnav/tests/golden/socialgroupnav.json'))
s = [x for x in d['scenes'] if x['name'] == 'single_10'][0]
pos = np.array(s['human_starts']); goals = np.array(s['human_goals'])
agents = list(zip(pos, goals)) + [(np.array(s['robot_start']), np.array(s['robot_goal']))]
def one():
    st = []
    for p, g in agents:
        v = np.array((g[0]-p[0], g[1]-p[1])); sp = np.linalg.norm(v); pv = v/sp if sp > 1 else v
        st.append((p[0], p[1], pv[0], pv[1], g[0], g[1]))
    sim = psf.Simulator(np.array(st), groups=[list(range(10))], obstacles=None)
    sim.step()
one()
samples = []
for _ in range(30):
    t = time.perf_counter()
    for _ in range(20): one()
    samples.append((time.perf_counter() - t) / 20)
print("median per env step (build + 1 step, 11 agents): %.1f us" % (statistics.median(samples) * 1e6))
