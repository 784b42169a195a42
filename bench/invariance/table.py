#!/usr/bin/env python3
"""Issue 10's variation table, measured with `motif solve REQUEST --json` (one process per solve).

Rows (placements from a seeded random.Random, so every run draws the same ones):
  obstacle  20 placements of stack_obstacle's obstacle: x, y ± 4 cm, yaw ± 30°, height 0.15–0.25 m
  turn      cup_blue (L2) turned about its axis by 0, 90, 180, 270° in stack_obstacle
  mirror    5 placements (cups and obstacle x, y ± 3 cm, alternately stack_left and stack_obstacle),
            each solved with the left hand and, mirrored left–right, with the right hand
  bimanual  service/requests/bimanual_stack.json (L2 in the right hand)
  baxter    service/requests/robots/baxter_stack{,_obstacle}.json (needs ../shared/robots)
  h1        service/requests/robots/h1_stack{,_obstacle}.json (needs ../shared/robots)
"Succeeded" is the result's status "converged", which includes the re-check (clearance along the
whole path, carried objects included, and every joint limit; solver/movement/movement.h).

Usage: python3 bench/invariance/table.py [--motif build/motif] [--solvers ipopt,lbfgs]
           [--rows obstacle,turn,mirror,bimanual,baxter,h1] [--out DIR]
Prints a Markdown table; every result goes to DIR/runs.jsonl (default: a temporary directory), and
DIR/margins.svg plots every run's re-check margin (distance − required of its tightest pair), by row.
"""
import argparse, copy, json, math, os, random, subprocess, sys, tempfile, time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))


def load(rel):
    with open(os.path.join(ROOT, rel)) as f:
        return json.load(f)


def absolutise(req, rel_dir):
    base = os.path.join(ROOT, rel_dir)
    for key in ('scene', 'primitive', 'robot'):
        if isinstance(req.get(key), str) and not os.path.isabs(req[key]):
            req[key] = os.path.normpath(os.path.join(base, req[key]))
    return req


class Runner:
    def __init__(self, motif, out):
        self.motif, self.out, self.n = motif, out, 0
        self.log = open(os.path.join(out, 'runs.jsonl'), 'a')

    def solve(self, req, solver, label):
        self.n += 1
        path = os.path.join(self.out, f'request_{self.n}.json')
        with open(path, 'w') as f:
            json.dump(req, f)
        t0 = time.time()
        p = subprocess.run([self.motif, 'solve', path, '--json', '--solver', solver], capture_output=True, text=True)
        wall = time.time() - t0
        try:
            r = json.loads(p.stdout)
        except json.JSONDecodeError:
            r = {'status': f'exit {p.returncode}', 'message': (p.stderr or p.stdout)[-300:]}
        r['_label'], r['_solver'], r['_exit'], r['_wall_s'], r['_request'] = label, solver, p.returncode, wall, path
        self.log.write(json.dumps({k: r.get(k) for k in ('_label', '_solver', '_exit', '_wall_s', '_request', 'status',
                                                         'message', 'cost', 'check', 'min_clearance', 'iterations')}) + '\n')
        self.log.flush()
        if sys.stderr.isatty():
            print(f'  {label} {solver}: {r["status"]} ({wall:.1f} s)', file=sys.stderr)
        return r


def imitation(r):
    return r.get('cost', {}).get('imitation', float('nan'))


def tightest(results):
    c = [r['check']['distance'] - r['check']['required'] for r in results if isinstance(r.get('check'), dict)
         and isinstance(r['check'].get('distance'), (int, float))]
    return min(c) if c else float('nan')


def failures(results):
    return '; '.join(sorted(set(f"{r['status']}: {r.get('message', '')[:100]}" for r in results if r['status'] != 'converged')))


PLOT = {}


def row(variation, solver, results, note=''):
    PLOT.setdefault(variation, []).extend((solver, r['check']['distance'] - r['check']['required'])
                                          if isinstance(r.get('check'), dict) else (solver, float('nan')) for r in results)
    ok = sum(r['status'] == 'converged' for r in results)
    im = [imitation(r) for r in results]
    print(f"| {variation} | {solver} | {ok}/{len(results)} | {tightest(results):+.4f} | "
          f"{min(im):.4f} – {max(im):.4f} | {note}{(' ' if note else '') + failures(results)} |", flush=True)


def write_margin_plot(path, groups):
    """groups: [(label, [(solver, margin_m), ...]), ...] -> an SVG strip chart, margins in cm, 0 marked."""
    colours = {'ipopt': '#1f77b4', 'lbfgs': '#d62728'}
    values = [m for _, runs in groups for _, m in runs if m == m]
    if not values:
        return
    lo, hi = min(min(values), 0.0) * 100, max(values) * 100
    lo, hi = lo - 0.1 * (hi - lo + 1e-9), hi + 0.1 * (hi - lo + 1e-9)
    W, H, left, top, bottom, row_w = max(720, 140 + 100 * len(groups)), 380, 70, 50, 110, 100
    y = lambda v: top + (hi - v) / (hi - lo) * (H - top - bottom)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="11">',
           f'<text x="{left}" y="18" font-size="13">re-check margin per run (cm): tightest pair distance − required; below 0 = not usable</text>',
           f'<line x1="{left}" y1="{y(0):.1f}" x2="{W - 20}" y2="{y(0):.1f}" stroke="#888" stroke-dasharray="4,3"/>',
           f'<line x1="{left}" y1="{top}" x2="{left}" y2="{H - bottom}" stroke="#000"/>']
    for k in range(6):
        v = lo + (hi - lo) * k / 5
        out.append(f'<text x="{left - 6}" y="{y(v) + 4:.1f}" text-anchor="end">{v:.3g}</text>')
    for g, (label, runs) in enumerate(groups):
        x0 = left + 20 + g * row_w
        for i, (solver, m) in enumerate(runs):
            if m != m:
                continue
            x = x0 + (10 if solver == 'ipopt' else 40) + (i % 10) * 2
            out.append(f'<circle cx="{x}" cy="{y(m * 100):.1f}" r="3" fill="{colours.get(solver, "#2ca02c")}" fill-opacity="0.7"/>')
        out.append(f'<text transform="translate({x0 + 30},{H - bottom + 12}) rotate(30)">{label}</text>')
    for i, (solver, c) in enumerate(colours.items()):
        out.append(f'<circle cx="{left + 10 + 70 * i}" cy="34" r="4" fill="{c}"/><text x="{left + 18 + 70 * i}" y="38">{solver}</text>')
    out.append('</svg>')
    with open(path, 'w') as f:
        f.write('\n'.join(out) + '\n')


def rpy(o):
    return o['pose'].setdefault('rpy', [0.0, 0.0, 0.0])


def mirror(scene):
    """Reflects a scene in the robot's sagittal plane (y → −y): X ↦ M X M with M = diag(1, −1, 1)."""
    s = copy.deepcopy(scene)
    def flip(pose):
        pose.setdefault('xyz', [0.0, 0.0, 0.0])[1] *= -1
        r = pose.setdefault('rpy', [0.0, 0.0, 0.0])
        r[0] *= -1
        r[2] *= -1
    for o in s['objects']:
        flip(o['pose'])
        for sh in o['shapes']:
            flip(sh.setdefault('pose', {}))
        if 'grasp' in o:
            flip(o['grasp'])
    s['name'] += '_mirrored'
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--motif', default=os.path.join(ROOT, 'build', 'motif'))
    ap.add_argument('--solvers', default='ipopt,lbfgs')
    ap.add_argument('--rows', default='obstacle,turn,mirror,bimanual,baxter,h1')
    ap.add_argument('--out', default=None)
    a = ap.parse_args()
    out = a.out or tempfile.mkdtemp(prefix='motif_invariance_')
    os.makedirs(out, exist_ok=True)
    run = Runner(a.motif, out)
    solvers = a.solvers.split(',')
    rows = a.rows.split(',')
    so = absolutise(load('service/requests/stack_obstacle.json'), 'service/requests')
    sl = absolutise(load('service/requests/stack_left.json'), 'service/requests')
    so_scene = load('model/assets/scenes/stack_obstacle.json')
    sl_scene = load('model/assets/scenes/stack_left.json')
    print(f'results: {out}/runs.jsonl\n')
    print('| variation | solver | succeeded | tightest re-check margin (m) | imitation | notes |')
    print('|---|---|---|---|---|---|')
    if 'obstacle' in rows:
        rng = random.Random(10)
        scenes = []
        for k in range(20):
            s = copy.deepcopy(so_scene)
            s['name'] = f'obstacle_{k}'
            ob = next(o for o in s['objects'] if o['name'] == 'obstacle')
            ob['pose']['xyz'][0] += rng.uniform(-0.04, 0.04)
            ob['pose']['xyz'][1] += rng.uniform(-0.04, 0.04)
            rpy(ob)[2] = rng.uniform(-math.pi / 6, math.pi / 6)
            h = rng.uniform(0.15, 0.25)
            ob['shapes'][0]['size'][2] = h
            ob['shapes'][0]['pose']['xyz'][2] = h / 2
            scenes.append(s)
        for solver in solvers:
            res = [run.solve(dict(so, name=s['name'], scene=s), solver, s['name']) for s in scenes]
            row('20 obstacle placements (±4 cm, ±30°, 0.15–0.25 m)', solver, res)
    if 'turn' in rows:
        for solver in solvers:
            res = []
            for deg in (0, 90, 180, 270):
                s = copy.deepcopy(so_scene)
                s['name'] = f'turned_{deg}'
                rpy(next(o for o in s['objects'] if o['name'] == 'cup_blue'))[2] = math.radians(deg)
                res.append(run.solve(dict(so, name=s['name'], scene=s), solver, s['name']))
            im = [imitation(r) for r in res]
            spread = (max(im) - min(im)) / min(im) if min(im) > 0 else float('nan')
            row('cup_blue turned 0/90/180/270° with the obstacle', solver, res,
                f'imitation {" / ".join(f"{v:.6f}" for v in im)}, relative spread {spread:.1e}.')
    if 'mirror' in rows:
        for solver in solvers:
            rng = random.Random(11)
            left0 = {'stack_left': run.solve(sl, solver, 'stack_left'), 'stack_obstacle': run.solve(so, solver, 'stack_obstacle')}
            lefts, rights = [], []
            for k in range(5):
                base_name = 'stack_obstacle' if k % 2 else 'stack_left'
                base = copy.deepcopy(so_scene if k % 2 else sl_scene)
                for o in base['objects']:
                    if o['name'] in ('cup_red', 'cup_blue', 'obstacle'):
                        o['pose']['xyz'][0] += rng.uniform(-0.03, 0.03)
                        o['pose']['xyz'][1] += rng.uniform(-0.03, 0.03)
                base['name'] = f'{base_name}_{k}'
                req = dict(so if k % 2 else sl, name=base['name'], scene=base)
                lefts.append((base_name, run.solve(dict(req, hand='left'), solver, base['name'] + '_left')))
                m = mirror(base)
                rights.append(run.solve(dict(req, name=m['name'], scene=m, hand='right'), solver, m['name'] + '_right'))
            same = [imitation(r) / imitation(l) for (_, l), r in zip(lefts, rights)]
            unperturbed = [imitation(r) / imitation(left0[n]) for (n, _), r in zip(lefts, rights)]
            row('right hand, mirrored scenes (5 placements)', solver, rights,
                'ratio to the left hand on the same placement unmirrored: ' + ', '.join(f'{v:.3f}' for v in same) +
                '; to the left hand on the unperturbed scene: ' + ', '.join(f'{v:.2f}' for v in unperturbed) +
                f'; left hand on the same placements {sum(l["status"] == "converged" for _, l in lefts)}/5.')
    if 'bimanual' in rows:
        bi = absolutise(load('service/requests/bimanual_stack.json'), 'service/requests')
        for solver in solvers:
            row('bimanual_stack (L2 in the right hand)', solver, [run.solve(bi, solver, 'bimanual_stack')])
    for robot in ('baxter', 'h1'):
        if robot not in rows:
            continue
        if not os.path.isdir(os.path.join(ROOT, '..', 'shared', 'robots')) and not os.environ.get('MOTIF_SHARED_DIR'):
            print(f'| {robot} | | not run: ../shared/robots not found | | | |')
            continue
        reqs = [absolutise(load(f'service/requests/robots/{robot}_{n}.json'), 'service/requests/robots')
                for n in ('stack', 'stack_obstacle')]
        for solver in solvers:
            res = [run.solve(r, solver, r['name']) for r in reqs]
            row(f'{robot}: {robot}_stack, {robot}_stack_obstacle', solver, res,
                'imitation ' + ', '.join(f'{imitation(r):.3f}' for r in res) + '.')
    short = {v: v.split(' (')[0].split(':')[0].replace(' with the obstacle', '').replace('cup_blue turned 0/90/180/270°', 'L2 turned')
             .replace('right hand, mirrored scenes', 'mirrored, right hand') for v in PLOT}
    write_margin_plot(os.path.join(out, 'margins.svg'), [(short[v], runs) for v, runs in PLOT.items()])
    print(f'\nplot: {out}/margins.svg')


if __name__ == '__main__':
    main()
