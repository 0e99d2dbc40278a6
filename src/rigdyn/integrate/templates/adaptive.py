"""Compiled event-accurate integrator: Dormand-Prince 5(4) with its 4th-order dense output.

Step-size control follows Hairer, Norsett & Wanner (1993), II.4, with the same error norm as scipy's
``RK45`` (scipy is the independent cross-check in the tests). After each accepted step every active
guard is evaluated at the step end and at three interior points of the dense output, so a guard that
only touches zero inside a step is still seen; the earliest crossing (in its declared direction) is
located by the Illinois method on the dense output to ``event_tol`` seconds, the reset is applied and
the integration restarts from the crossing. More than ``EVENT_WINDOW`` events within
``EVENT_WINDOW / max_event_rate`` seconds end the run with status ``EVENT_CAP``.

Re-arming a guard that has just fired: the located state lies up to ``event_tol`` past the surface
(the root's far side), so a reset that turns the motion back (an impact) leaves the guard on its
firing side for a moment, about to cross back in the other direction. The guard is therefore armed
with its value a nudge ``nu`` later along the new motion (second order, so that a return to the
surface within the nudge is seen), and its crossings are bracketed from that point on, never from
the reset point, where its value has the other sign: a crossing against the guard's direction is
not taken for one in it. Where the motion leaves the surface (to first order) and is yet back on the
firing side a nudge later (to second order), the guard has crossed twice within ``nu``, the second
time in its direction: a Zeno accumulation (a ball coming to rest) that the nudge cannot resolve,
and the run ends with ``EVENT_CAP`` at the last resolved event instead of passing through the guard.

Delays read a history of accepted steps (their dense-output polynomials), and a lag of 0 the present
state (so one compiled system runs with or without its delay); steps land on the
breaking points t0 + k lag of constant lags (``tstops``, from the run's lag values, which the
compiled code reads from ``p``), where the solution's derivatives jump, and on the sample instants
of the system's discrete update. The history reaches ``max_lag`` back, also from the run's values.
"""

# A template: rigdyn.integrate.assemble prepends, for one system, the dispatch functions (field,
# guard_values, jump, lags), the system's kernels (sample, history) and constants (directions,
# terminal, n_guards, n_delays, n_inputs, delay_states, has_sample); rigdyn.core.codegen binds
# the decorators jit and inline and compiles the file once per system structure. The
# per-stage helpers are @glue (assemble.LEAN): inlined by LLVM, so a stage passes no arrays in a call.
# assemble.LEAN also gives copy(src, dst), the loop that stands for array assignments.
# ruff: noqa: F821

from rigdyn.integrate.numerics import A, B, C, E, EVENT_WINDOW, INTERIOR, P, ROOT_ITERATIONS, dense


@jit
def move_rows(src, dst, start, n):
    """dst[:n] = src[start:start + n] along the first axis of C-ordered arrays of any rank (the same
    array too: rows move towards the front)."""
    row = src.size // max(src.shape[0], 1)  # values per row
    a, b = src.reshape(src.size), dst.reshape(dst.size)
    for i in range(n * row):
        b[i] = a[start * row + i]

@glue
def delayed(t, y, z, p, t0, x0, hist, n_hist, w):
    """Fill w[1] with delayed states at t from the step history (binary search)."""
    if n_delays == 0:
        return
    xd, lagbuf, hbuf = w[1], w[2], w[3]
    ht, hh, hend, hy, hq = hist
    lags(t, y, z, p, lagbuf)
    # the delays sharing a lag share its search and history; the trip count is read from an array,
    # not the constant n_delays, so that LLVM does not unroll the search at every inlined call site
    s_done, lo = np.nan, np.int64(0)
    for i in range(lagbuf.shape[0]):
        s = t - lagbuf[i]
        j = delay_states[i]
        if lagbuf[i] == 0.0:  # a lag of 0 reads the present state
            xd[i] = y[j]
            continue
        if s <= t0 or n_hist == 0:
            if s != s_done:
                history(s, t0, x0, p, hbuf)
                s_done = s
            xd[i] = hbuf[j]
            continue
        if s != s_done:
            lo, hi = np.int64(0), n_hist - 1
            if s < ht[0]:
                hi = lo
            while lo < hi:  # last step starting at or before s
                mid = (lo + hi + 1) // 2
                if ht[mid] <= s:
                    lo = mid
                else:
                    hi = mid - 1
            s_done = s
        th = (s - ht[lo]) / hh[lo]
        q = hq[lo]
        xd[i] = hy[lo, j] + hh[lo] * th * (q[j, 0] + th * (q[j, 1] + th * (q[j, 2] + th * q[j, 3])))

@glue
def deriv(t, y, z, p, mode, t0, x0, hist, n_hist, w, out):
    delayed(t, y, z, p, t0, x0, hist, n_hist, w)
    field(t, y, w[1], z, p, mode, w[0], out)

@glue
def guards_at(t, y, z, p, mode, t0, x0, hist, n_hist, w, g):
    delayed(t, y, z, p, t0, x0, hist, n_hist, w)
    guard_values(t, y, w[1], z, p, mode, w[0], g)

@lean
def deriv_call(t, y, z, p, mode, t0, x0, hist, n_hist, w, out):
    """deriv() as a call, for the paths taken at an event, a sample or a stop (@glue is inlined at
    every call site, and with it the system's vector field)."""
    deriv(t, y, z, p, mode, t0, x0, hist, n_hist, w, out)


@lean
def guards_call(t, y, z, p, mode, t0, x0, hist, n_hist, w, g):
    """guards_at() as a call, for the same paths."""
    guards_at(t, y, z, p, mode, t0, x0, hist, n_hist, w, g)


@jit
def vertex(a, fa, b, fb, c, fc):
    """Abscissa of the extremum of the parabola through three points (b if they are collinear)."""
    den = (b - a) * (fb - fc) - (b - c) * (fb - fa)
    if den == 0.0:
        return b
    v = b - 0.5 * ((b - a) ** 2 * (fb - fc) - (b - c) ** 2 * (fb - fa)) / den
    return min(max(v, a), c)


@jit
def illinois(k, lo, hi, glo, ghi, t, h, x, Q, z, p, mode, t0, x0, hist, n_hist, w, xs, g, event_tol):
    """Fraction of the step where guard k crosses zero in [lo, hi], on the dense output."""
    side = 0
    for _ in range(ROOT_ITERATIONS):
        if (hi - lo) * h <= event_tol or ghi == 0.0:
            break
        tm = (lo * ghi - hi * glo) / (ghi - glo)
        if not (lo < tm < hi):
            tm = 0.5 * (lo + hi)
        dense(tm, h, x, Q, xs)
        guards_at(t + tm * h, xs, z, p, mode, t0, x0, hist, n_hist, w, g)
        gm = g[k]
        if gm == 0.0:
            return tm
        if (gm > 0.0) == (ghi > 0.0):
            hi, ghi = tm, gm
            if side == 1:
                glo *= 0.5
            side = 1
        else:
            lo, glo = tm, gm
            if side == -1:
                ghi *= 0.5
            side = -1
    return hi


@jit
def grow(hist, n_hist, t_now, max_lag):
    """Drop history older than max_lag, or double the buffers when all of it is still needed."""
    ht, hh, hend, hy, hq = hist
    keep = 0
    while keep < n_hist - 1 and hend[keep] < t_now - 1.5 * max_lag:
        keep += 1
    if keep > n_hist // 4:
        m = n_hist - keep
        for a in (ht, hh, hend):
            move_rows(a, a, keep, m)
        move_rows(hy, hy, keep, m)
        move_rows(hq, hq, keep, m)
        return hist, m
    cap = 2 * ht.shape[0]
    nht, nhh, nhe = np.empty(cap), np.empty(cap), np.empty(cap)
    nhy, nhq = np.empty((cap, hy.shape[1])), np.empty((cap, hq.shape[1], 4))
    for a, b in ((ht, nht), (hh, nhh), (hend, nhe)):
        move_rows(a, b, np.int64(0), n_hist)
    move_rows(hy, nhy, np.int64(0), n_hist)
    move_rows(hq, nhq, np.int64(0), n_hist)
    return (nht, nhh, nhe, nhy, nhq), n_hist

@jit
def solve(x, z, mode, p, key, t0, t1, rtol, atol, h_init, h_max, event_tol, save_t, tstops,
          sample_period, max_lag, max_steps, max_rate, out_x, out_mode, ev_t, ev_k, ev_xb, ev_xa, ev_m):
    nx = x.shape[0]
    x0 = x.copy()
    w = (np.zeros(n_inputs), np.zeros(max(n_delays, 1)), np.zeros(max(n_delays, 1)), np.zeros(nx))
    cap = 256 if n_delays > 0 else 1
    hist = (np.empty(cap), np.empty(cap), np.empty(cap), np.empty((cap, nx)), np.empty((cap, nx, 4)))
    # counters passed to functions start as int64, not as literals (each literal compiles the callee once more)
    n_hist = np.int64(0)
    K = np.empty((7, nx))
    Q = np.empty((nx, 4))
    y_new, ytmp, xs = np.empty(nx), np.empty(nx), np.empty(nx)
    ng = max(n_guards, 1)
    g, armed, g_prev = np.empty(ng), np.full(ng, np.nan), np.empty(ng)
    g_back, g_root = np.empty(ng), np.empty(ng)
    # per guard: where in the step its previous two checked values lie (fractions of the step), and
    # the time from which a guard that has just fired is armed (-inf: armed at every step start)
    s_prev, s_back, arm_t = np.empty(ng), np.empty(ng), np.full(ng, -np.inf)
    times = np.full(EVENT_WINDOW, -np.inf)
    n_ev, n_steps, n_rej, n_rhs, i_save, i_stop = 0, 0, 0, 0, 0, 0
    status = Status.SUCCESS
    t = t0
    k_sample = np.int64(0)
    if has_sample:
        delayed(t, x, z, p, t0, x0, hist, n_hist, w)
        sample(k_sample, t, x, w[1], z, p, key)
        k_sample += 1
    deriv_call(t, x, z, p, mode, t0, x0, hist, n_hist, w, K[0])
    n_rhs += 1
    if n_guards > 0:
        guards_call(t, x, z, p, mode, t0, x0, hist, n_hist, w, g)
        copy(g, armed)
    while i_save < save_t.shape[0] and save_t[i_save] <= t:
        copy(x, out_x[i_save])
        out_mode[i_save] = mode
        i_save += 1
    while i_stop < tstops.shape[0] and tstops[i_stop] <= t:
        i_stop += 1
    # initial step (Hairer et al. II.4, first estimate only)
    d0, d1 = 0.0, 0.0
    for i in range(nx):
        sc = atol + abs(x[i]) * rtol
        d0 += (x[i] / sc) ** 2
        d1 += (K[0, i] / sc) ** 2
    d0, d1 = math.sqrt(d0 / nx), math.sqrt(d1 / nx)
    h = h_init if h_init > 0 else (1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1)
    h = min(h, h_max, t1 - t0)
    h_min = 1e-14 * max(1.0, abs(t0), abs(t1))
    while t < t1:
        if n_steps >= max_steps:
            status = Status.MAX_STEPS
            break
        target = t1
        if i_stop < tstops.shape[0]:
            target = min(target, tstops[i_stop])
        t_sample = t0 + k_sample * sample_period
        if has_sample:
            target = min(target, t_sample)
        if n_delays > 0:
            lags(t, x, z, p, w[2])
            for i in range(n_delays):
                if w[2][i] > 0.0:
                    h = min(h, w[2][i])
        h = min(h, h_max)
        if t + h >= target - 1e-12 * max(1.0, abs(target)) or t + h > target:
            h = target - t
        # stages
        for s in range(1, 6):
            for i in range(nx):
                acc = 0.0
                for r in range(s):
                    acc += A[s, r] * K[r, i]
                ytmp[i] = x[i] + h * acc
            deriv(t + C[s] * h, ytmp, z, p, mode, t0, x0, hist, n_hist, w, K[s])
        for i in range(nx):
            acc = 0.0
            for r in range(6):
                acc += B[r] * K[r, i]
            y_new[i] = x[i] + h * acc
        t_new = target if h == target - t else t + h
        deriv(t_new, y_new, z, p, mode, t0, x0, hist, n_hist, w, K[6])
        n_rhs += 6
        err = 0.0
        for i in range(nx):
            acc = 0.0
            for r in range(7):
                acc += E[r] * K[r, i]
            sc = atol + max(abs(x[i]), abs(y_new[i])) * rtol
            err += (h * acc / sc) ** 2
        err = math.sqrt(err / nx)
        if not (err <= 1.0):
            n_rej += 1
            h *= 0.2 if not math.isfinite(err) else max(0.2, 0.9 * err ** -0.2)
            if h < h_min:
                status = Status.NON_FINITE if not math.isfinite(err) else Status.STEP_TOO_SMALL
                break
            continue
        n_steps += 1
        for i in range(nx):
            for c in range(4):
                acc = 0.0
                for r in range(7):
                    acc += K[r, i] * P[r, c]
                Q[i, c] = acc
        # events: check guards at interior points of the dense output, then locate the first;
        # a guard whose magnitude dips between checkpoints is probed at the parabola's vertex
        first, t_event, post = np.int64(-1), t_new, 0.0  # int64, not a literal: jump is compiled once
        if n_guards > 0:
            for k in range(n_guards):
                g_prev[k], g_back[k] = armed[k], np.nan
                s_prev[k] = max(0.0, (arm_t[k] - t) / h)  # a guard re-armed after a reset: from there
                s_back[k] = 0.0
            for ci in range(INTERIOR.shape[0]):
                th = INTERIOR[ci]
                dense(th, h, x, Q, xs)
                guards_at(t + th * h, xs, z, p, mode, t0, x0, hist, n_hist, w, g)
                for k in range(n_guards):
                    if th <= s_prev[k]:  # not armed yet: it fired less than a nudge ago
                        continue
                    gk, ak, th_lo = g[k], g_prev[k], s_prev[k]
                    if math.isnan(gk) or math.isnan(ak) or ak == 0.0:
                        g_back[k], g_prev[k], s_back[k], s_prev[k] = ak, gk, th_lo, th
                        continue
                    lo, hi, glo, ghi = th_lo, th, ak, gk
                    if gk != 0.0 and (gk > 0.0) == (ak > 0.0):
                        bk, th_back = g_back[k], s_back[k]
                        crossed = False
                        if not math.isnan(bk) and abs(ak) < abs(bk) and abs(ak) < abs(gk) and (bk > 0.0) == (ak > 0.0):
                            tv = vertex(th_back, bk, th_lo, ak, th, gk)
                            dense(tv, h, x, Q, xs)
                            guards_call(t + tv * h, xs, z, p, mode, t0, x0, hist, n_hist, w, g_root)
                            if g_root[k] == 0.0 or (g_root[k] > 0.0) != (ak > 0.0):
                                lo, glo = (th_back, bk) if tv < th_lo else (th_lo, ak)
                                hi, ghi, crossed = tv, g_root[k], True
                        if not crossed:
                            g_back[k], g_prev[k], s_back[k], s_prev[k] = ak, gk, th_lo, th
                            continue
                    rising = glo < 0.0
                    if (directions[k] == 1 and not rising) or (directions[k] == -1 and rising):
                        g_back[k], g_prev[k], s_back[k], s_prev[k] = ak, gk, th_lo, th
                        continue
                    tk = t + h * illinois(k, lo, hi, glo, ghi, t, h, x, Q, z, p, mode, t0, x0, hist, n_hist,
                                          w, xs, g_root, event_tol)
                    if first < 0 or tk < t_event:
                        first, t_event, post = k, tk, 1.0 if rising else -1.0
                if first >= 0:
                    break
        t_end = t_event if first >= 0 else t_new
        # record the step (up to the event) in the delay history (none is read when every lag is 0)
        # and the outputs
        if n_delays > 0 and max_lag > 0.0:
            if n_hist == hist[0].shape[0]:
                hist, n_hist = grow(hist, n_hist, t, max_lag)
            hist[0][n_hist], hist[1][n_hist], hist[2][n_hist] = t, h, t_end
            copy(x, hist[3][n_hist])
            for i in range(nx):
                for c in range(4):
                    hist[4][n_hist, i, c] = Q[i, c]
            n_hist += 1
        while i_save < save_t.shape[0] and save_t[i_save] <= t_end:
            dense((save_t[i_save] - t) / h, h, x, Q, xs)
            copy(xs, out_x[i_save])
            out_mode[i_save] = mode
            i_save += 1
        factor = 10.0 if err == 0.0 else min(10.0, max(0.2, 0.9 * err ** -0.2))
        if first < 0:
            copy(y_new, x)
            t = t_new
            copy(K[6], K[0])
            if n_guards > 0:
                guards_at(t, x, z, p, mode, t0, x0, hist, n_hist, w, g)
                for k in range(n_guards):
                    if arm_t[k] > t:  # fired less than a nudge ago: keeps the value it was armed with
                        continue
                    if math.isnan(g[k]):
                        armed[k] = np.nan
                    elif g[k] != 0.0:
                        armed[k] = g[k]
            changed = False
            if has_sample and t >= t_sample:
                sample(k_sample, t, x, w[1], z, p, key)
                k_sample += 1
                changed = True
            while i_stop < tstops.shape[0] and t >= tstops[i_stop]:
                i_stop += 1
                changed = True
            if changed:
                deriv_call(t, x, z, p, mode, t0, x0, hist, n_hist, w, K[0])
                n_rhs += 1
                if n_guards > 0:
                    guards_call(t, x, z, p, mode, t0, x0, hist, n_hist, w, g)
                    for k in range(n_guards):
                        if arm_t[k] <= t and (math.isnan(g[k]) or (g[k] != 0.0 and not armed[k] == 0.0)):
                            armed[k] = g[k]
            h *= factor
            continue
        # the event: state at the crossing from the dense output, then the jump
        dense((t_event - t) / h, h, x, Q, xs)
        copy(xs, x)
        t = t_event
        guards_call(t, x, z, p, mode, t0, x0, hist, n_hist, w, g)
        if n_ev < ev_t.shape[0]:
            ev_t[n_ev], ev_k[n_ev] = t, first
            copy(x, ev_xb[n_ev])
        mode = jump(first, t, x, w[0], z, p, mode)
        if n_ev < ev_t.shape[0]:
            copy(x, ev_xa[n_ev])
            ev_m[n_ev] = mode
        n_ev += 1
        slot = n_ev % EVENT_WINDOW
        if t - times[slot] < EVENT_WINDOW / max_rate:
            status = Status.EVENT_CAP
        times[slot] = t
        if terminal[first]:
            status = Status.TERMINATED
        if status != Status.SUCCESS:
            break
        guards_call(t, x, z, p, mode, t0, x0, hist, n_hist, w, g)
        for k in range(n_guards):
            if arm_t[k] <= t:
                armed[k] = g[k]
        deriv_call(t, x, z, p, mode, t0, x0, hist, n_hist, w, K[0])
        n_rhs += 1
        if not math.isnan(g[first]):
            # the guard that fired sits at zero, up to event_tol past it: armed with its value a
            # nudge later along the new motion, from where its crossings are bracketed (module
            # docstring); first order (xs) for the direction it leaves in, Heun (ytmp) for where it is
            nudge = max(100.0 * event_tol, 1e-12 * abs(t))
            for i in range(nx):
                xs[i] = x[i] + nudge * K[0, i]
            guards_call(t + nudge, xs, z, p, mode, t0, x0, hist, n_hist, w, g)
            leaves = g[first] != 0.0 and (g[first] > 0.0) != (post > 0.0)
            deriv_call(t + nudge, xs, z, p, mode, t0, x0, hist, n_hist, w, K[1])
            n_rhs += 1
            for i in range(nx):
                ytmp[i] = x[i] + 0.5 * nudge * (K[0, i] + K[1, i])
            guards_call(t + nudge, ytmp, z, p, mode, t0, x0, hist, n_hist, w, g)
            back = g[first] == 0.0 or (g[first] > 0.0) == (post > 0.0)
            if leaves and back:  # crossed again, in its direction, within the nudge: unresolvable
                status = Status.EVENT_CAP
                break
            armed[first], arm_t[first] = g[first], t + nudge
        else:
            armed[first], arm_t[first] = np.nan, -np.inf
        # an event that lands on a stop or a sample instant: pass the stop, take the sample
        while i_stop < tstops.shape[0] and t >= tstops[i_stop]:
            i_stop += 1
        if has_sample and t >= t0 + k_sample * sample_period:
            sample(k_sample, t, x, w[1], z, p, key)
            k_sample += 1
            deriv_call(t, x, z, p, mode, t0, x0, hist, n_hist, w, K[0])
            n_rhs += 1
            guards_call(t, x, z, p, mode, t0, x0, hist, n_hist, w, g)
            for k in range(n_guards):
                if k != first and arm_t[k] <= t and (math.isnan(g[k]) or g[k] != 0.0):
                    armed[k] = g[k]
    return status, i_save, n_ev, n_steps, n_rej, n_rhs, mode
