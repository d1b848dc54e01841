"""Move a solution from one mesh to another, stage by stage (coarse sweep -> full plan)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner.compiled.solvers import CompiledProblem
from planner.ocp.layout import ProblemShape


def resample(
    parts: dict[str, np.ndarray],
    source: ProblemShape,
    target: CompiledProblem,
    heading_xy: tuple[float, float] | None = None,
) -> np.ndarray:
    """Guess for ``target`` from solution blocks ``parts`` of a ``source``-shaped problem.

    States are interpolated linearly in each stage's normalised time; controls
    are taken from the source interval that covers each target interval's start.
    """
    shape = target.shape
    if source.failsafe and not shape.failsafe:
        # A plan with the stuck-payload branch starts one without it (the conventional
        # drop from its plan): the branch's blocks are left behind.
        source = replace(source, failsafe=False)
    if [n for n, _ in source.stages] != [n for n, _ in shape.stages]:
        raise ValueError("resample needs the same stages (same release model)")
    if source.failsafe != shape.failsafe:
        raise ValueError("resample needs the stuck-payload branch in both shapes or neither")
    X_src, U_src = parts["X"], parts["U"]
    X: list[np.ndarray] = []
    U: list[np.ndarray] = []
    node_src = 0
    for (_, n_src), (_, n_dst) in zip(source.stages, shape.stages, strict=True):
        s_src = np.linspace(0.0, 1.0, n_src + 1)
        s_dst = np.linspace(0.0, 1.0, n_dst + 1)
        block = X_src[node_src : node_src + n_src + 1]
        stage_x = np.column_stack(
            [np.interp(s_dst, s_src, block[:, i]) for i in range(block.shape[1])]
        )
        X.append(stage_x if not X else stage_x[1:])
        idx = np.minimum((s_dst[:-1] * n_src).astype(int), n_src - 1)
        U.append(U_src[node_src + idx])
        node_src += n_src
    out = {"X": np.vstack(X), "U": np.vstack(U), "tau": parts["tau"], "t_ff": parts["t_ff"]}
    for name in shape.release_class.node_variables:  # one value per release node
        s_src = np.linspace(0.0, 1.0, source.release + 1)
        s_dst = np.linspace(0.0, 1.0, shape.release + 1)
        out[name] = np.interp(s_dst, s_src, parts[name])
    if shape.failsafe:  # the branch from its node 0, the release node X[k_rel]
        branch = np.vstack([X_src[source.release_node], parts["XF"]])
        out.update(_branch(branch, parts["UF"], shape.failsafe_intervals))
        out["tau_F"] = parts["tau_F"]
    if "heading" in target.layout.blocks:
        out["heading"] = parts["heading"] if "heading" in parts else np.asarray(heading_xy)
    return target.layout.pack(out)


def _branch(nodes: np.ndarray, controls: np.ndarray, n_dst: int) -> dict[str, np.ndarray]:
    """The stuck-payload branch's XF and UF on ``n_dst`` intervals, as the stages are
    moved (``nodes`` from the release node on, ``controls`` one per interval)."""
    n_src = len(controls)
    s_src = np.linspace(0.0, 1.0, n_src + 1)
    s_dst = np.linspace(0.0, 1.0, n_dst + 1)
    XF = np.column_stack([np.interp(s_dst, s_src, nodes[:, i]) for i in range(nodes.shape[1])])
    idx = np.minimum((s_dst[:-1] * n_src).astype(int), n_src - 1)
    return {"XF": XF[1:], "UF": controls[idx]}
