"""Exact constraint Jacobian and Hessian of the Lagrangian that exploit mapped blocks.

CasADi's automatic derivatives of an MX NLP push every colour of the global sparsity pattern
through every mapped per-interval function, computing mostly zeros. Here they are assembled
from per-call derivatives instead:

* one symbolic (SX) Jacobian / Hessian per block function, with respect to its own inputs,
  mapped over the calls: ``blockdiag(J_k)``, ``blockdiag(H_k)``;
* the chain rule through the (mostly linear) expressions that feed the blocks (node states,
  repeated stance parameters, interval lengths W(x)): ``dg/dy blockdiag(J_k) dW/dx`` and
  ``dW/dx^T blockdiag(H_k) dW/dx + sum_j nu_j hess(W_j)``;
* CasADi's MX derivatives for everything else (objective, point constraints, unregistered
  maps), with the block outputs y replaced by free symbols.

The Hessian is exact when the Lagrangian is (structurally) linear in the block outputs, with
no products of block outputs and decision variables -- true for defects, scaled path
constraints and component selections. :func:`structured_hessian` checks this and returns None
otherwise, so the caller falls back to CasADi's Hessian. The Jacobian needs no condition.

Measured on a 34-40 interval Long Jump stance (Radau 3, ~2000 variables): Hessian 3x and
Jacobian 2-3x faster per evaluation than CasADi's, identical iterates. Multiple shooting gains
little: the symbolic Hessian of an RK4 step (~1e5 instructions per substep for the 14-state
Long Jump model) is inherently expensive.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

FunctionHook = Callable[[ca.Function], ca.Function]
"""Replaces a per-call derivative Function before it is mapped (e.g. by a compiled one)."""


@dataclass(frozen=True)
class MappedBlock:
    """A per-call function ``fn`` evaluated for ``n`` calls through ``fn.map(n)``.

    ``inputs`` are the mapped (horizontally concatenated) input expressions, ``outputs`` the
    mapped outputs as they appear in the NLP expressions.
    """

    fn: ca.Function
    n: int
    inputs: tuple[ca.MX, ...]
    outputs: tuple[ca.MX, ...]


def _local_hessian(block: MappedBlock, used: list[int] | None = None) -> ca.Function | None:
    """``(w_1..w_r, mu_1..mu_m) -> (hess_w l, grad_w l)`` with ``l = sum_i <mu_i, out_i(w)>``
    over the outputs ``used`` (default all): outputs the NLP never reads (e.g. a point
    function's total GRF when only the spring force is bounded) would only add work."""
    fn = block.fn
    if fn.is_a("SXFunction"):
        sym: type = ca.SX
    else:
        try:
            fn = fn.expand()
            sym = ca.SX
        except RuntimeError:
            sym = ca.MX
    ins = [sym.sym(f"w{i}", fn.sparsity_in(i)) for i in range(fn.n_in())]
    picked = list(range(fn.n_out())) if used is None else used
    mus = [sym.sym(f"mu{i}", fn.size_out(i)) for i in picked]
    all_outs = fn.call(ins)
    outs = [all_outs[i] for i in picked]
    lag = 0
    for mu, out in zip(mus, outs):
        lag += ca.dot(mu, out)
    w = ca.vertcat(*[ca.vec(v) for v in ins])
    hess, grad = ca.hessian(lag, w)
    return ca.Function(f"{block.fn.name()}_local_hess", ins + mus, [hess, grad])


def _stacked_inputs(block: MappedBlock) -> ca.MX:
    """All calls' local input vectors, call-major: [w_0; w_1; ...; w_{n-1}]."""
    rows = []
    for i, expr in enumerate(block.inputs):
        per_call = block.fn.numel_in(i)
        rows.append(ca.reshape(ca.MX(expr), per_call, block.n))
    return ca.vec(ca.vertcat(*rows))


def structured_hessian(
    x: ca.MX,
    p: ca.MX,
    f: ca.MX,
    g: ca.MX,
    blocks: list[MappedBlock],
    hook: FunctionHook | None = None,
) -> ca.Function | None:
    """Upper-triangular Hessian of ``lam_f f + lam_g^T g`` as an IPOPT ``hess_lag`` Function,
    or None when the structure does not allow it (then use CasADi's own Hessian).

    ``hook`` may replace each per-call Hessian Function (same signature) before mapping.
    """
    if not blocks:
        return None
    try:
        return _structured_hessian(x, p, f, g, blocks, hook)
    except RuntimeError:
        # e.g. a block function without symbolic derivatives (external code): fall back.
        return None


def _structured_hessian(
    x: ca.MX,
    p: ca.MX,
    f: ca.MX,
    g: ca.MX,
    blocks: list[MappedBlock],
    hook: FunctionHook | None,
) -> ca.Function | None:
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", g.numel())
    block_outputs = [out for b in blocks for out in b.outputs]
    free = [ca.MX.sym(f"y{i}", out.sparsity()) for i, out in enumerate(block_outputs)]
    f_sub, g_sub = ca.graph_substitute([f, g], block_outputs, free)
    lag = lam_f * f_sub + (ca.dot(lam_g, g_sub) if g.numel() else 0)
    y_all = ca.vertcat(*[ca.vec(v) for v in free])
    x_y = ca.vertcat(x, y_all)
    mu_all = ca.gradient(lag, y_all)
    # Exactness needs d lag / d y to be (structurally) independent of x and y: lag linear in
    # y, no x*y products.
    if ca.depends_on(mu_all, x_y):
        return None
    # Block outputs used in ways graph_substitute does not catch stay in the graph and are
    # differentiated by CasADi in part 1, so the result is exact either way.

    # Expressions may still contain x and y structurally (e.g. if_else branch conditions,
    # whose derivative is zero): evaluate them at the actual block outputs.
    actual = [ca.MX(o) for o in block_outputs]

    # Part 1: everything outside the blocks (block outputs held fixed).
    hess_rest = ca.hessian(lag, x)[0]
    rest_fn = ca.Function("rest", [x, p, lam_f, lam_g, *free], [hess_rest, mu_all])
    total, mu_all = rest_fn.call([x, p, lam_f, lam_g, *actual])

    # Part 2: each block through the chain rule.
    # Which block outputs f and g read at all: forward-mode sparsity is exact here, while the
    # reverse-mode gradient above marks every input of a mapped term Function as used.
    fg = ca.vertcat(f_sub, g_sub)
    read = [ca.jacobian(fg, ca.vec(y)).nnz() > 0 for y in free]
    offset = 0
    index = 0
    for block in blocks:
        mus = []
        for out in block.outputs:
            size = out.numel()
            mus.append(ca.reshape(mu_all[offset:offset + size], out.size1(), out.size2()))
            offset += size
        used = [i for i, mu in enumerate(mus) if mu.nnz() > 0 and read[index + i]]
        index += len(block.outputs)
        if not used:
            continue  # outputs not used by the NLP (e.g. evaluated for reporting only)
        local = _local_hessian(block, used)
        if local is None:
            return None
        if hook is not None:
            local = hook(local)
        mapped = local.map(block.n)
        h_mapped, grad_mapped = mapped.call([*[ca.MX(v) for v in block.inputs],
                                             *[mus[i] for i in used]])
        nw = local.size1_out(0)
        blocks_h = ca.horzsplit(h_mapped, nw)
        h_diag = ca.diagcat(*blocks_h)
        w_stack = _stacked_inputs(block)
        jac_w = ca.jacobian(w_stack, x)
        total = total + ca.mtimes(jac_w.T, ca.mtimes(h_diag, jac_w))
        nu = ca.MX.sym("nu", w_stack.numel())
        second = ca.hessian(ca.dot(nu, w_stack), x)[0]
        if second.nnz() > 0:
            second_fn = ca.Function("second", [x, p, nu], [second])
            total = total + second_fn(x, p, ca.vec(grad_mapped))
    return ca.Function(
        "nlp_hess_l", [x, p, lam_f, lam_g], [ca.triu(total)],
        ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"],
    )


def _local_jacobian(block: MappedBlock, used: list[int] | None = None) -> ca.Function:
    """``(w_1..w_r) -> (d out_i / d w)`` for the outputs ``used`` (default all), symbolic (SX
    when possible)."""
    fn = block.fn
    sym: type = ca.SX
    if not fn.is_a("SXFunction"):
        try:
            fn = fn.expand()
        except RuntimeError:
            sym = ca.MX
    ins = [sym.sym(f"w{i}", fn.sparsity_in(i)) for i in range(fn.n_in())]
    outs = fn.call(ins)
    picked = range(len(outs)) if used is None else used
    w = ca.vertcat(*[ca.vec(v) for v in ins])
    return ca.Function(
        f"{block.fn.name()}_local_jac", ins, [ca.jacobian(ca.vec(outs[i]), w) for i in picked]
    )


def structured_jacobian(
    x: ca.MX,
    p: ca.MX,
    g: ca.MX,
    blocks: list[MappedBlock],
    hook: FunctionHook | None = None,
) -> ca.Function | None:
    """``(x, p) -> (g, dg/dx)`` as an IPOPT ``jac_g`` Function using per-call Jacobians of the
    mapped blocks (chain rule ``dg/dy * blockdiag(dy_k/dw_k) * dW/dx``), or None if no block
    output enters ``g`` or the blocks cannot be differentiated symbolically."""
    if not blocks or g.numel() == 0:
        return None
    try:
        return _structured_jacobian(x, p, g, blocks, hook)
    except RuntimeError:
        return None


def _structured_jacobian(
    x: ca.MX,
    p: ca.MX,
    g: ca.MX,
    blocks: list[MappedBlock],
    hook: FunctionHook | None,
) -> ca.Function | None:
    block_outputs = [out for b in blocks for out in b.outputs]
    free = [ca.MX.sym(f"y{i}", out.sparsity()) for i, out in enumerate(block_outputs)]
    (g_sub,) = ca.graph_substitute([g], block_outputs, free)
    jac_x = ca.jacobian(g_sub, x)
    offset = 0
    used = False
    parts = []
    for block in blocks:
        n_out = len(block.outputs)
        ys = free[offset:offset + n_out]
        offset += n_out
        dg_dy = [ca.jacobian(g_sub, ca.vec(y)) for y in ys]
        if all(d.nnz() == 0 for d in dg_dy):
            continue
        used = True
        read = [i for i, d in enumerate(dg_dy) if d.nnz() > 0]
        local = _local_jacobian(block, read)
        if hook is not None:
            local = hook(local)
        mapped = local.map(block.n)
        jacs = mapped.call([ca.MX(v) for v in block.inputs])
        jac_w = ca.jacobian(_stacked_inputs(block), x)
        nw = jac_w.size1() // block.n
        for i, jac_local in zip(read, jacs):
            d = dg_dy[i]
            rows_per_call = block.fn.numel_out(i)
            # Output i of call k occupies rows [k*rows, (k+1)*rows) of vec(y) because each call
            # owns a contiguous block of columns (column-major).
            diag = ca.diagcat(*ca.horzsplit(jac_local, nw))
            if diag.size1() != rows_per_call * block.n:
                return None
            parts.append(ca.mtimes(d, ca.mtimes(diag, jac_w)))
    if not used:
        return None
    total = jac_x
    for part in parts:
        total = total + part
    # Evaluate dg/dx and dg/dy at the actual block outputs.
    fn = ca.Function("jac_parts", [x, p, *free], [g_sub, total])
    g_val, jac_val = fn.call([x, p, *[ca.MX(o) for o in block_outputs]])
    return ca.Function("nlp_jac_g", [x, p], [g_val, jac_val], ["x", "p"], ["g", "jac_g_x"])
