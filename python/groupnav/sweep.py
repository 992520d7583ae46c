"""``python -m groupnav.sweep configs/sweeps/NAME.toml [--address auto] [--out sweeps/NAME]``:
seeds × configs × grids of overrides, each run a Ray task that trains (``groupnav.train``)
into its own folder and evaluates its model (``groupnav.evaluate``), then one merged report
with Student-t 95 % confidence intervals over seeds (``docs/sweeps.md``).

A sweep file::

    name = "paper_seeds"
    seeds = [1, 2, 3, 4, 5]
    iterations = 7000                 # optional: replaces every config's length

    [[configs]]
    name = "group-aware"
    config = "configs/train/group_aware.toml"
    [configs.override]                # optional: fields of that config, by dotted path
    "world.group_reward" = 0.25

    [grid]                            # optional: every combination, applied to every config
    "world.group_reward" = [0.0, 0.1, 0.25, 0.5]

    [eval]
    settings = ["single/5", "single/10", "stochastic/5", "stochastic/10"]
    trials = 250
    seed = 0
    world = "paper"

    [resources]
    cpus = 1                          # Ray CPUs per run
    threads = 1                       # RAYON_NUM_THREADS inside a run
    max_retries = 3                   # Ray retries of a run whose worker died

Runs write only their own folders (``OUT/runs/<config>[__overrides]/seed<S>/``: the
overridden ``train.toml``, the run folder ``train/`` and ``eval.json``). Rerunning a sweep
skips runs with an ``eval.json`` and resumes the others from their checkpoints
(bit-identical to an uninterrupted run); a run that fails for a reason of its own is
reported with its error and the others go on.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import itertools
import json
import math
import os
import sys
import tempfile
from dataclasses import dataclass, field
from typing import Any

from ._groupnav import check_config, t_half_width, table_columns

_TOP = {"name", "seeds", "iterations", "configs", "grid", "eval", "resources"}
_EVAL = {"settings", "trials", "seed", "world"}
_RESOURCES = {"cpus", "threads", "max_retries"}
CRASH_ENV = "GROUPNAV_SWEEP_CRASH"  # tests: the run id whose first attempt's worker dies


class SweepError(ValueError):
    """A bad sweep file or output folder (raised before any run starts)."""


@dataclass(frozen=True)
class Run:
    """One training run of a sweep."""

    id: str
    variant: str
    config: str
    overrides: dict = field(default_factory=dict)
    seed: int = 0


@dataclass
class Sweep:
    """A parsed and checked sweep file."""

    name: str
    path: str
    runs: list
    variants: list
    iterations: int | None
    settings: list
    trials: int
    eval_seed: int
    world: str
    cpus: float
    threads: int
    max_retries: int
    digest: str


def _load_toml(path: str) -> dict:
    from .socialforce import _load_toml as load

    return load(path)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def dump_toml(table: dict) -> str:
    """A TOML document for a table of scalars, arrays and nested tables."""
    lines: list[str] = []

    def emit(t: dict, prefix: str) -> None:
        scalars = {k: v for k, v in t.items() if not isinstance(v, dict)}
        tables = {k: v for k, v in t.items() if isinstance(v, dict)}
        if prefix and (scalars or not tables):
            lines.append(f"[{prefix}]")
        for k, v in scalars.items():
            lines.append(f"{json.dumps(k)} = {_toml_value(v)}")
        for k, v in tables.items():
            emit(v, f"{prefix}.{json.dumps(k)}" if prefix else json.dumps(k))

    emit(table, "")
    return "\n".join(lines) + "\n"


def _set(table: dict, dotted: str, value: Any) -> None:
    keys = dotted.split(".")
    for k in keys[:-1]:
        sub = table.setdefault(k, {})
        if not isinstance(sub, dict):
            raise SweepError(f"override {dotted}: `{k}` is a value, not a table")
        table = sub
    table[keys[-1]] = value


def _slug(overrides: dict) -> str:
    return "__".join(f"{k}={_toml_value(v)}".replace("/", "_").replace('"', "") for k, v in overrides.items())


def _atomic_write(path: str, text: str) -> None:
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def load(path: str | os.PathLike, root: str | os.PathLike = ".") -> Sweep:
    """Reads and checks a sweep file: every key, every config and every override (by the
    trainers' own config parsers), before anything runs. Raises ``SweepError`` naming the
    file and the key."""
    path, root = os.fspath(path), os.fspath(root)
    if not os.path.exists(path):
        raise FileNotFoundError(f"sweep file {path} does not exist")
    try:
        doc = _load_toml(path)
    except Exception as e:
        raise SweepError(f"sweep file {path}: {e}") from e

    def bad(msg: str) -> SweepError:
        return SweepError(f"sweep file {path}: {msg}")

    for key in doc:
        if key not in _TOP:
            raise bad(f"unknown key `{key}` (expected one of {sorted(_TOP)})")
    name = doc.get("name") or os.path.splitext(os.path.basename(path))[0]
    seeds = doc.get("seeds", [])
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) and s >= 0 for s in seeds):
        raise bad(f"`seeds` = {seeds!r}: expected a non-empty list of non-negative integers")
    iterations = doc.get("iterations")
    if iterations is not None and (not isinstance(iterations, int) or iterations < 1):
        raise bad(f"`iterations` = {iterations!r}: expected a positive integer")
    configs = doc.get("configs", [])
    if not isinstance(configs, list) or not configs:
        raise bad("`configs` is empty: name at least one [[configs]] entry")
    grid = doc.get("grid", {})
    if not isinstance(grid, dict):
        raise bad("`grid` must be a table of lists")
    for k, values in grid.items():
        if not isinstance(values, list) or not values:
            raise bad(f"grid `{k}` = {values!r}: expected a non-empty list")
    ev = doc.get("eval", {})
    for key in ev:
        if key not in _EVAL:
            raise bad(f"unknown key `eval.{key}` (expected one of {sorted(_EVAL)})")
    settings = ev.get("settings", ["single/5", "single/10", "stochastic/5", "stochastic/10"])
    parsed_settings = []
    for s in settings:
        try:
            grouping, n = s.split("/")
            n = int(n)
        except (AttributeError, ValueError):
            raise bad(f"eval.settings: `{s}` is not GROUPING/N (e.g. single/5)") from None
        if grouping not in ("single", "stochastic"):
            raise bad(f"eval.settings: `{s}`: grouping must be single or stochastic")
        parsed_settings.append((grouping, n))
    trials = ev.get("trials", 250)
    if not isinstance(trials, int) or trials < 1:
        raise bad(f"`eval.trials` = {trials!r}: expected a positive integer")
    res = doc.get("resources", {})
    for key in res:
        if key not in _RESOURCES:
            raise bad(f"unknown key `resources.{key}` (expected one of {sorted(_RESOURCES)})")
    cpus = float(res.get("cpus", 1))
    threads = int(res.get("threads", 1))
    max_retries = int(res.get("max_retries", 3))
    if cpus <= 0 or threads < 1 or max_retries < 0:
        raise bad("resources: cpus > 0, threads >= 1 and max_retries >= 0 are required")

    runs, variants = [], []
    keys = list(grid)
    combos = list(itertools.product(*(grid[k] for k in keys))) or [()]
    for k, entry in enumerate(configs):
        if not isinstance(entry, dict) or "config" not in entry:
            raise bad(f"configs[{k}] needs `config` (a training config file)")
        for key in entry:
            if key not in ("name", "config", "override"):
                raise bad(f"configs[{k}]: unknown key `{key}` (name, config, override)")
        cfg_path = entry["config"]
        full = cfg_path if os.path.isabs(cfg_path) else os.path.join(root, cfg_path)
        if not os.path.exists(full):
            raise bad(f"configs[{k}].config: {cfg_path} does not exist")
        base_name = entry.get("name") or os.path.splitext(os.path.basename(cfg_path))[0]
        fixed = dict(entry.get("override", {}))
        for combo in combos:
            over = dict(fixed)
            over.update(dict(zip(keys, combo)))
            variant = base_name + (("__" + _slug(dict(zip(keys, combo)))) if keys else "")
            table = _load_toml(full)
            for dotted, value in over.items():
                _set(table, dotted, value)
            # Check the overridden config with the trainers' own parser (unknown fields and
            # bad values are errors there), from a temporary file.
            with tempfile.TemporaryDirectory() as tmp:
                probe = os.path.join(tmp, "train.toml")
                with open(probe, "w") as f:
                    f.write(dump_toml(table))
                try:
                    check_config(probe, root, iterations=iterations)
                except ValueError as e:
                    where = ", ".join(over) or "no override"
                    raise bad(f"config {variant} ({cfg_path} with {where}): {e}") from None
            variants.append(variant)
            for seed in seeds:
                runs.append(Run(f"{variant}/seed{seed}", variant, cfg_path, over, seed))
    digest = hashlib.sha256(
        json.dumps({"runs": [r.__dict__ for r in runs], "iterations": iterations}, sort_keys=True,
                   default=str).encode()
    ).hexdigest()
    return Sweep(name, path, runs, variants, iterations, parsed_settings, trials,
                 int(ev.get("seed", 0)), str(ev.get("world", "paper")), cpus, threads,
                 max_retries, digest)


def prepare(sweep: Sweep, out: str, root: str) -> None:
    """Makes the output folder (or checks that it holds this sweep) and writes every run's
    overridden training config."""
    os.makedirs(out, exist_ok=True)
    marker = os.path.join(out, "sweep.json")
    if os.path.exists(marker):
        with open(marker) as f:
            held = json.load(f)
        if held.get("digest") != sweep.digest:
            raise SweepError(
                f"output folder {out} holds another sweep ({held.get('name')!r} from "
                f"{held.get('file')}); choose another --out"
            )
    else:
        _atomic_write(marker, json.dumps({"name": sweep.name, "file": sweep.path,
                                          "digest": sweep.digest}, indent=2))
    for run in sweep.runs:
        d = os.path.join(out, "runs", run.id)
        os.makedirs(d, exist_ok=True)
        full = run.config if os.path.isabs(run.config) else os.path.join(root, run.config)
        table = _load_toml(full)
        for dotted, value in run.overrides.items():
            _set(table, dotted, value)
        path = os.path.join(d, "train.toml")
        text = dump_toml(table)
        if not os.path.exists(path) or open(path).read() != text:
            _atomic_write(path, text)


def execute(run_dir: str, root: str, seed: int, iterations: int | None, settings: list,
            trials: int, eval_seed: int, world: str, run_id: str) -> dict:
    """Trains (or resumes) one run and evaluates its model; returns what it did."""
    import groupnav

    done = os.path.join(run_dir, "eval.json")
    if os.path.exists(done):
        with open(done) as f:
            return {"id": run_id, "trained": False, "report": json.load(f)}
    train_dir = os.path.join(run_dir, "train")
    config = os.path.join(run_dir, "train.toml")
    resume = os.path.exists(os.path.join(train_dir, "checkpoint.safetensors"))
    crash_marker = os.path.join(run_dir, ".crashed-once")
    if os.environ.get(CRASH_ENV) == run_id and not os.path.exists(crash_marker):
        # Tests: this worker dies after one unit of work (its checkpoint written).
        groupnav.train(config, out=train_dir, root=root, seed=seed, iterations=iterations,
                       resume=resume, stop_after=1, progress=False)
        open(crash_marker, "w").close()
        os._exit(1)
    groupnav.train(config, out=train_dir, root=root, seed=seed, iterations=iterations,
                   resume=resume, progress=False)
    model = os.path.join(train_dir, "model.safetensors")
    reports = [
        groupnav.evaluate(model, setting=g, humans=n, trials=trials, seed=eval_seed, world=world)
        for g, n in settings
    ]
    report = dict(reports[0])
    report["settings"] = [s for r in reports for s in r["settings"]]
    _atomic_write(done, json.dumps(report))
    return {"id": run_id, "trained": True, "report": report}


def run(sweep: Sweep, out: str, root: str = ".", address: str | None = None,
        num_cpus: int | None = None) -> dict:
    """Runs every run of ``sweep`` on Ray (a local cluster unless ``address``) and writes
    the merged report; returns it."""
    import ray

    root, out = os.path.abspath(root), os.path.abspath(out)
    prepare(sweep, out, root)
    started_here = not ray.is_initialized()
    if started_here:
        kwargs = {"include_dashboard": False, "log_to_driver": False}
        if address:
            ray.init(address=address, **kwargs)
        else:
            ray.init(num_cpus=num_cpus, **kwargs)
    try:
        total = ray.cluster_resources().get("CPU", 0)
        if sweep.cpus > total:
            raise SweepError(
                f"sweep file {sweep.path}: resources.cpus = {sweep.cpus} per run, but the "
                f"cluster has {total} CPUs"
            )
        task = ray.remote(execute).options(
            num_cpus=sweep.cpus,
            max_retries=sweep.max_retries,
            retry_exceptions=False,
            runtime_env={"env_vars": {"RAYON_NUM_THREADS": str(sweep.threads),
                                      **({CRASH_ENV: os.environ[CRASH_ENV]}
                                         if CRASH_ENV in os.environ else {})}},
        )
        pending = {
            task.remote(os.path.join(out, "runs", r.id), root, r.seed, sweep.iterations,
                        sweep.settings, sweep.trials, sweep.eval_seed, sweep.world, r.id): r
            for r in sweep.runs
        }
        results, failed = {}, {}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            ref = ready[0]
            r = pending.pop(ref)
            try:
                results[r.id] = ray.get(ref)
            except Exception as e:  # the run's own error (or retries exhausted)
                failed[r.id] = str(e).strip().splitlines()[-1][:500]
                print(f"groupnav.sweep: run {r.id} failed: {failed[r.id]}", file=sys.stderr)
    finally:
        if started_here:
            ray.shutdown()
    report = merge(sweep, out, failed)
    report["trained"] = sum(1 for v in results.values() if v["trained"])
    return report


def merge(sweep: Sweep, out: str, failed: dict | None = None) -> dict:
    """The merged report from the runs' own ``eval.json``: per variant and setting, every
    Table I metric's mean over seeds, the half-width of its 95 % Student-t interval and the
    per-seed values (a count's value is its total over the trials, any other metric's its
    mean, as Table I shows them). Writes ``report.{json,md,csv}`` (and ``report.png`` if
    matplotlib is installed)."""
    columns = table_columns()
    rows = []
    for variant in sweep.variants:
        evals = {}
        for r in sweep.runs:
            if r.variant != variant:
                continue
            p = os.path.join(out, "runs", r.id, "eval.json")
            if os.path.exists(p):
                with open(p) as f:
                    evals[r.seed] = json.load(f)
        for g, n in sweep.settings:
            name = f"{g}/{n}"
            row = {"config": variant, "setting": name, "seeds": sorted(evals), "metrics": {}}
            for header, key, is_count, decimals in columns:
                values = []
                for seed in sorted(evals):
                    s = next(s for s in evals[seed]["settings"] if s["setting"] == name)
                    m = s["policies"][0]["metrics"][key]
                    v = m["total"] if is_count else m["mean"]
                    values.append(float("nan") if v is None else float(v))
                finite = [v for v in values if math.isfinite(v)]
                mean = sum(finite) / len(finite) if finite else float("nan")
                row["metrics"][key] = {
                    "header": header, "mean": mean, "ci95": t_half_width(values, 0.95),
                    "values": values, "decimals": decimals,
                }
            rows.append(row)
    report = {"name": sweep.name, "file": sweep.path, "trials": sweep.trials,
              "eval_seed": sweep.eval_seed, "world": sweep.world, "rows": rows,
              "failed": failed or {}}
    _atomic_write(os.path.join(out, "report.json"), json.dumps(_finite(report), indent=2))
    _atomic_write(os.path.join(out, "report.md"), markdown(report, columns))
    with open(os.path.join(out, "report.csv.tmp"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["config", "setting", "metric", "mean", "ci95", "n_seeds", "values"])
        for row in rows:
            for key, m in row["metrics"].items():
                w.writerow([row["config"], row["setting"], key, m["mean"], m["ci95"],
                            len(m["values"]), " ".join(repr(v) for v in m["values"])])
    os.replace(os.path.join(out, "report.csv.tmp"), os.path.join(out, "report.csv"))
    figure(report, os.path.join(out, "report.png"))
    return report


def _finite(x):
    """``x`` with every NaN or infinity replaced by ``None`` (strict JSON)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_finite(v) for v in x]
    return x


def _cell(m: dict) -> str:
    d = m["decimals"]
    if not math.isfinite(m["mean"]):
        return "–"
    if not math.isfinite(m["ci95"]):
        return f"{m['mean']:.{d}f}"
    return f"{m['mean']:.{d}f} ± {m['ci95']:.{max(d, 1)}f}"


def markdown(report: dict, columns) -> str:
    """The report as a Markdown table: mean ± 95 % CI half-width over seeds."""
    head = ["config", "setting", "seeds"] + [h for h, _, _, _ in columns]
    lines = [f"Sweep `{report['name']}` ({report['file']}): {report['trials']} trials per "
             f"setting, evaluation seed {report['eval_seed']}, world {report['world']}; "
             "mean over seeds ± half-width of the 95 % Student-t interval (counts are totals "
             "over the trials, as in Table I).", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in report["rows"]:
        cells = [row["config"], row["setting"], str(len(row["seeds"]))]
        cells += [_cell(row["metrics"][k]) for _, k, _, _ in columns]
        lines.append("| " + " | ".join(cells) + " |")
    if report["failed"]:
        lines += ["", "Failed runs:"] + [f"- `{k}`: {v}" for k, v in sorted(report["failed"].items())]
    return "\n".join(lines) + "\n"


def figure(report: dict, path: str) -> bool:
    """Successes and group intersections per configuration and setting with 95 % error
    bars; ``False`` (and nothing written) without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    rows = report["rows"]
    configs = sorted({r["config"] for r in rows}, key=[r["config"] for r in rows].index)
    settings = sorted({r["setting"] for r in rows}, key=[r["setting"] for r in rows].index)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    width = 0.8 / max(1, len(configs))
    for ax, key, title in ((axes[0], "eval/success", "successes"),
                           (axes[1], "eval/group_intersections", "group intersections")):
        for k, c in enumerate(configs):
            ms = [next(r for r in rows if r["config"] == c and r["setting"] == s)["metrics"][key]
                  for s in settings]
            xs = [i + k * width for i in range(len(settings))]
            ax.bar(xs, [m["mean"] for m in ms], width,
                   yerr=[0 if not math.isfinite(m["ci95"]) else m["ci95"] for m in ms],
                   capsize=3, label=c)
        ax.set_xticks([i + width * (len(configs) - 1) / 2 for i in range(len(settings))])
        ax.set_xticklabels(settings)
        ax.set_title(f"{title} per {report['trials']} trials (mean over seeds, 95 % CI)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path + ".tmp.png", dpi=100)
    plt.close(fig)
    os.replace(path + ".tmp.png", path)
    return True


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", help="a sweep file (configs/sweeps/NAME.toml)")
    parser.add_argument("--address", default=None, help="an existing Ray cluster (auto, or HOST:PORT)")
    parser.add_argument("--out", default=None, help="output folder (default: sweeps/NAME)")
    parser.add_argument("--root", default=".", help="where relative paths are read from")
    parser.add_argument("--num-cpus", type=int, default=None, help="CPUs of a local cluster")
    args = parser.parse_args(argv)
    try:
        sweep = load(args.sweep, args.root)
        out = args.out or os.path.join(args.root, "sweeps", sweep.name)
        report = run(sweep, out, args.root, address=args.address, num_cpus=args.num_cpus)
    except (SweepError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    print(markdown(report, table_columns()))
    print(f"{len(sweep.runs)} runs ({report['trained']} trained now, {len(report['failed'])} "
          f"failed): {out}/report.{{md,csv,json,png}}", file=sys.stderr)


if __name__ == "__main__":
    main()
