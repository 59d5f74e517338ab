#!/usr/bin/env python3
"""Plots for `fmp report`: SR vs T (every planner), SR vs N, T vs N and SR vs flow steps, read from an
fmp results database.

Usage: plot_results.py --results res.db --out report/   (needs Debian's python3-matplotlib)
The numbers are the same SQL aggregates the Markdown report prints.
"""
import argparse
import json
import os
import sqlite3
import sys


def runs(con):
    """Table-study fmp eval runs with at least one result: (id, suite_hash, N, flow_steps, selection)."""
    out = []
    for rid, suite, settings in con.execute(
            "SELECT id, suite_hash, settings_json FROM eval_runs WHERE id IN (SELECT eval_run_id FROM eval_results) "
            "ORDER BY id"):
        s = json.loads(settings)
        if s.get("kind") != "fmp" or s.get("study") == "diversity":
            continue
        if "guidance" in s or "repair" in s or s.get("goal_completion") is False:
            continue  # the sweeps are plain fmp-N; these are points in SR vs T
        out.append((rid, suite, s.get("candidates"), s.get("flow_steps"), s.get("selection", "first-valid")))
    return out


def all_runs(con):
    """Every table-study eval run with results, the latest per (suite, planner label): (id, suite, label)."""
    best = {}
    for rid, suite, label, settings in con.execute(
            "SELECT id, suite_hash, planner, settings_json FROM eval_runs WHERE id IN (SELECT eval_run_id FROM eval_results) "
            "ORDER BY id"):
        if json.loads(settings).get("study") == "diversity":
            continue
        best[(suite, label)] = (rid, suite, label)
    return list(best.values())


def stats(con, rid):
    sr, t = con.execute(
        "SELECT 100.0 * avg(success_5cm), avg(CASE WHEN status <> 'error' THEN time_s END) FROM eval_results "
        "WHERE eval_run_id = ?", (rid,)).fetchone()
    return sr, t


def latest(rows, key):
    """One run per key: the latest (highest id), as the report's columns."""
    best = {}
    for r in rows:
        best[key(r)] = r
    return list(best.values())


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--results", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is missing: apt-get install python3-matplotlib", file=sys.stderr)
        return 1
    con = sqlite3.connect("file:%s?mode=ro" % a.results, uri=True)
    os.makedirs(a.out, exist_ok=True)
    # SR vs T: one point per planner (and per N), the Pareto view.
    points = all_runs(con)
    if points:
        fig, ax = plt.subplots(figsize=(6, 4))
        markers = "osD^v<>"
        point_suites = sorted({p[1] for p in points})
        for k, suite in enumerate(point_suites):
            for rid, _, label in (p for p in points if p[1] == suite):
                sr, t = stats(con, rid)
                if sr is None or t is None or t <= 0:
                    continue
                ax.scatter([t], [sr], marker=markers[k % len(markers)], color="C%d" % k)
                ax.annotate(label, (t, sr), textcoords="offset points", xytext=(4, 3), fontsize=7)
        ax.set_xscale("log")
        ax.set_xlabel("T (s, mean per task)")
        ax.set_ylabel("SR (%) — 5 cm / 15°")
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "sr_vs_t.png"), dpi=120)
        plt.close(fig)
        print(os.path.join(a.out, "sr_vs_t.png"))
    rows = [r for r in runs(con) if r[4] == "first-valid"]
    suites = sorted({r[1] for r in rows})
    # N sweep at the default 20 flow steps.
    n_rows = latest([r for r in rows if r[3] == 20], key=lambda r: (r[1], r[2]))
    if len({(r[1], r[2]) for r in n_rows}) >= 2:
        for name, idx, ylabel in (("sr_vs_n.png", 0, "SR (%) — 5 cm / 15°"), ("time_vs_n.png", 1, "T (s)")):
            fig, ax = plt.subplots(figsize=(5, 3.5))
            for suite in suites:
                pts = sorted((r[2], stats(con, r[0])[idx]) for r in n_rows if r[1] == suite)
                if len(pts) >= 2:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=suite[:16])
            ax.set_xscale("log")
            ax.set_xlabel("N (candidates)")
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            if len(suites) > 1:
                ax.legend()
            fig.tight_layout()
            fig.savefig(os.path.join(a.out, name), dpi=120)
            plt.close(fig)
            print(os.path.join(a.out, name))
    # Flow-step sweep, one line per N.
    fs_rows = latest(rows, key=lambda r: (r[1], r[2], r[3]))
    lines = {}
    for r in fs_rows:
        lines.setdefault((r[1], r[2]), []).append(r)
    lines = {k: v for k, v in lines.items() if len({r[3] for r in v}) >= 2}
    if lines:
        fig, ax = plt.subplots(figsize=(5, 3.5))
        for (suite, n), rs in sorted(lines.items()):
            pts = sorted((r[3], stats(con, r[0])[0]) for r in rs)
            label = "fmp-%d" % n + ("" if len(suites) == 1 else " " + suite[:16])
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=label)
        ax.set_xlabel("flow (Euler) steps")
        ax.set_ylabel("SR (%) — 5 cm / 15°")
        ax.grid(True, alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "sr_vs_flow_steps.png"), dpi=120)
        plt.close(fig)
        print(os.path.join(a.out, "sr_vs_flow_steps.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
