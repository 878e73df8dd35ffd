# Analyses the output of build/bench/settle_study (issue 13, docs/performance.md "Settling"):
# for each rest criterion, when it ends settling and how far the perceived flatness and coverage
# then are from their values after the study's long settle. Usage: python3 scripts/settle_study.py DIR (holding study_a.csv, study_b.csv).
import csv, os, sys, collections
steps = collections.defaultdict(list); perc = collections.defaultdict(list)
for fn, off in (('study_a.csv', 0), ('study_b.csv', 10)):
    for r in csv.DictReader(open(os.path.join(sys.argv[1] if len(sys.argv) > 1 else '.', fn))):
        if r.get("f") is None: continue
        key = (int(r['state']) + off, int(r['pull']))
        vals = [float(r[c]) for c in "abcdef"]
        (steps if r['kind'] == 'step' else perc)[key].append((float(r['t']), vals))
def first(key, pred, tmin=0.1):
    if isinstance(pred, tuple) and pred[0] == 'fixed': return pred[1]
    if isinstance(pred, tuple) and pred[0] == 'wm':
        t = first(key, lambda v: v[4] >= 0 and v[4] < 0.005); return min(t if t else 9, pred[1])
    if isinstance(pred, tuple) and pred[0] == 'old2':
        t = first(key, 'old'); return min(t if t else 9, pred[1])
    if pred == 'old':
        dt = steps[key][1][0] - steps[key][0][0]  # the study's step
        every = round(0.1 / dt)  # the rule compares every settle_window (0.1 s)
        for t, v in steps[key]:
            m = round(t/dt) - 1
            if m % every == 0 and m >= every and v[0] < 0.005: return t
        return None
    for t, v in steps[key]:
        if t >= tmin - 1e-9 and pred(v): return t
    return None
def perceived_at(key, t):
    for tp, v in perc[key]:
        if tp + 1e-9 >= t: return v
    return perc[key][-1][1]
cands = {
  'OLD (pairs, anchored)': 'old',
  'max<5mm/s (sliding, ~old)': lambda v: v[0] < 0.005,
  'max<10mm/s': lambda v: v[0] < 0.010,
  'max<20mm/s': lambda v: v[0] < 0.020,
  'max<40mm/s': lambda v: v[0] < 0.040,
  'rms<1mm/s': lambda v: v[1] < 0.001,
  'rms<2mm/s': lambda v: v[1] < 0.002,
  'p99<5mm/s': lambda v: v[2] < 0.005,
  'p99<10mm/s': lambda v: v[2] < 0.010,
  'winmean max<5mm/s': lambda v: v[4] >= 0 and v[4] < 0.005,
  'winmean max<10mm/s': lambda v: v[4] >= 0 and v[4] < 0.010,
  'max<20 & rms<2': lambda v: v[0] < 0.020 and v[1] < 0.002,
  'ke<1e-6': lambda v: v[3] < 1e-6,
  'ke<1e-5': lambda v: v[3] < 1e-5,
  'ke<1e-7': lambda v: v[3] < 1e-7,
  'ke<3e-6': lambda v: v[3] < 3e-6,
  'fixed 0.3s': ('fixed', 0.3),
  'fixed 0.5s': ('fixed', 0.5),
  'fixed 0.8s': ('fixed', 0.8),
  'fixed 1.0s': ('fixed', 1.0),
  'fixed 1.2s': ('fixed', 1.2),
  'fixed 1.5s': ('fixed', 1.5),
  'fixed 2.0s': ('fixed', 2.0),
  'winmean<5 capped 2s': ('wm', 2.0),
  'winmean<5 capped 1.5s': ('wm', 1.5),
  'old capped 2s': ('old2', 2.0),
  'max<10 & rms<1': lambda v: v[0] < 0.010 and v[1] < 0.001,
}
keys = sorted(k for k in steps if perc[k] and perc[k][-1][0] >= 2.99)
print(len(keys), 'pulls')
for name, pred in cands.items():
    ts, dg, dc, dm = [], [], [], []
    for k in keys:
        t = first(k, pred); t = t if t is not None else 3.0
        ts.append(t); p = perceived_at(k, t); ref = perc[k][-1][1]
        dg.append(abs(p[0] - ref[0])); dc.append(abs(p[2] - ref[2])); dm.append(abs(p[3] - ref[3]))
    ts.sort()
    print(f"{name:28s} t med {ts[len(ts)//2]:.3f} max {ts[-1]:.3f} | dGlobal% max {max(dg):.2f} mean {sum(dg)/len(dg):.2f} | dCov% max {max(dc):.2f} mean {sum(dc)/len(dc):.2f} | dCovMesh max {max(dm):.4f}")
# noise floor: spread of perceived values from 2.0 s on
sp = [max(v[0] for t, v in perc[k] if t >= 1.99) - min(v[0] for t, v in perc[k] if t >= 1.99) for k in keys]
print('noise floor global spread 2..3 s: max', max(sp), 'mean', sum(sp)/len(sp))
for k in keys:
    ref=perc[k][-1][1]
    print(k, ' '.join(f'{t:.2f}:{v[0]-ref[0]:+.1f}/{v[2]-ref[2]:+.1f}' for t,v in perc[k]))
for name in ('OLD (pairs, anchored)', 'winmean max<5mm/s'):
    ts = [first(k, cands[name]) for k in keys]
    print(name, 'settled before 2 s:', sum(1 for t in ts if t is not None and t <= 2.0), 'of', len(ts), sorted(round(t,2) for t in ts if t))
