"""Compiled fixed-step RK4 for one member at a time, with guard crossings located inside a step.

A step of size h from t_a: RK4 to t_b; if a guard changed sign (in its declared direction) the
crossing is located on the cubic Hermite interpolant of (x_a, f_a, x_b, f_b) by the Illinois method,
the state at the crossing is recomputed by an RK4 sub-step of length t* - t_a, the guard's reset is
applied and the rest of the step is integrated in the new mode, so members stay on the common grid.
Delayed states are read from a ring buffer of grid values and derivatives (cubic Hermite), which keeps
RK4's fourth order when every lag is at least one step.

``run_ensemble`` runs ``member`` over chunks of members in parallel.
"""

# A template: rigdyn.integrate.assemble prepends, for one system, the dispatch functions (field,
# guard_values, jump), the system's kernels (sample, lags, history) and constants (directions,
# terminal, n_guards, n_delays, n_inputs, delay_states, has_sample); rigdyn.core.codegen binds
# the decorators jit, inline and parallel and compiles the file once per system structure.
# ruff: noqa: F821

from rigdyn.integrate.numerics import EVENT_WINDOW, MAX_EVENTS_PER_STEP, ROOT_ITERATIONS, ROOT_RTOL, hermite

@inline
def delayed(t, y, z, p, t0, h, x0, w, newest):
    """Fill w.xd with the delayed states at t; False if a lag reaches into the current step."""
    if n_delays == 0:
        return True
    u, xd, lagbuf, hbuf, ring_x, ring_f = w[0], w[1], w[2], w[3], w[4], w[5]
    lags(t, y, z, p, lagbuf)
    size = ring_x.shape[0]
    for i in range(n_delays):
        s = t - lagbuf[i]
        j = delay_states[i]
        if s <= t0:
            history(s, t0, x0, p, hbuf)
            xd[i] = hbuf[j]
            continue
        pos = (s - t0) / h
        m = int(math.floor(pos + 1e-9))
        th = max(pos - m, 0.0)
        if m > newest or (m == newest and th > 1e-9) or newest - m >= size - 1:
            return False
        if m == newest:
            xd[i] = ring_x[m % size, j]
            continue
        a0, a1 = m % size, (m + 1) % size
        xd[i] = hermite(th, h, ring_x[a0, j], ring_f[a0, j], ring_x[a1, j], ring_f[a1, j])
    return True

@inline
def deriv(t, y, z, p, mode, t0, h, x0, w, newest, out):
    ok = delayed(t, y, z, p, t0, h, x0, w, newest)
    field(t, y, w[1], z, p, mode, w[0], out)
    return ok

@inline
def guards_at(t, y, z, p, mode, t0, h, x0, w, newest, g):
    delayed(t, y, z, p, t0, h, x0, w, newest)
    guard_values(t, y, w[1], z, p, mode, w[0], g)

@inline
def rk4(t, y, dt, k1, z, p, mode, t0, h, x0, w, newest, out):
    # explicit loops: array expressions would allocate a temporary at every stage
    k2, k3, k4, tmp = w[6], w[7], w[8], w[9]
    nx = y.shape[0]
    for i in range(nx):
        tmp[i] = y[i] + 0.5 * dt * k1[i]
    ok = deriv(t + 0.5 * dt, tmp, z, p, mode, t0, h, x0, w, newest, k2)
    for i in range(nx):
        tmp[i] = y[i] + 0.5 * dt * k2[i]
    ok &= deriv(t + 0.5 * dt, tmp, z, p, mode, t0, h, x0, w, newest, k3)
    for i in range(nx):
        tmp[i] = y[i] + dt * k3[i]
    ok &= deriv(t + dt, tmp, z, p, mode, t0, h, x0, w, newest, k4)
    for i in range(nx):
        out[i] = y[i] + (dt / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return ok

@jit
def locate(k, ta, xa, fa, tb, xb, fb, glo, ghi, z, p, mode, t0, h, x0, w, newest, g):
    """Crossing time of guard k in (ta, tb] on the Hermite interpolant (Illinois method)."""
    lo, hi = ta, tb
    dt = tb - ta
    tmp = w[9]
    side = 0
    for _ in range(ROOT_ITERATIONS):
        if hi - lo <= ROOT_RTOL * max(1.0, abs(hi)):
            break
        tm = (lo * ghi - hi * glo) / (ghi - glo)
        if not (lo < tm < hi):
            tm = 0.5 * (lo + hi)
        for i in range(xa.shape[0]):
            tmp[i] = hermite((tm - ta) / dt, dt, xa[i], fa[i], xb[i], fb[i])
        guards_at(tm, tmp, z, p, mode, t0, h, x0, w, newest, g)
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
def member(x, z, mode, p, key, t0, h, n_steps, save_every, sample_every, max_lag, max_rate,
           out_x, out_mode, j):
    nx = x.shape[0]
    x0 = x.copy()
    size = int(math.ceil(max_lag / h)) + 3 if n_delays > 0 else 2
    w = (np.zeros(n_inputs), np.zeros(max(n_delays, 1)), np.zeros(max(n_delays, 1)), np.zeros(nx),
         np.zeros((size, nx)), np.zeros((size, nx)), np.empty(nx), np.empty(nx), np.empty(nx),
         np.empty(nx))
    ring_x, ring_f = w[4], w[5]
    k1, fb, xs, xe = np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx)
    ng = max(n_guards, 1)
    g_a, g_b, armed = np.empty(ng), np.empty(ng), np.full(ng, np.nan)
    times = np.full(EVENT_WINDOW, -np.inf)
    n_events = 0
    status = Status.SUCCESS
    for n in range(n_steps + 1):
        t = t0 + n * h
        if n % save_every == 0:
            out_x[n // save_every, j, :] = x
            out_mode[n // save_every, j] = mode
        if n == n_steps or status != Status.SUCCESS:
            break
        ring_x[n % size, :] = x
        ok = deriv(t, x, z, p, mode, t0, h, x0, w, n, k1)
        if has_sample and n % sample_every == 0:
            sample(n // sample_every, t, x, w[1], z, p, key)
            deriv(t, x, z, p, mode, t0, h, x0, w, n, k1)
        ring_f[n % size, :] = k1
        if n_guards > 0:
            guards_at(t, x, z, p, mode, t0, h, x0, w, n, g_a)
            for k in range(n_guards):
                if math.isnan(g_a[k]):
                    armed[k] = np.nan
                elif g_a[k] != 0.0:
                    armed[k] = g_a[k]
        ta, tb = t, t0 + (n + 1) * h
        for _ in range(MAX_EVENTS_PER_STEP + 1):
            ok &= rk4(ta, x, tb - ta, k1, z, p, mode, t0, h, x0, w, n, xs)
            if n_guards == 0:
                break
            guards_at(tb, xs, z, p, mode, t0, h, x0, w, n, g_b)
            first, t_first = -1, tb
            for k in range(n_guards):
                if math.isnan(g_b[k]) or math.isnan(armed[k]) or armed[k] == 0.0:
                    continue
                if g_b[k] != 0.0 and (g_b[k] > 0.0) == (armed[k] > 0.0):
                    continue
                rising = armed[k] < 0.0
                if (directions[k] == 1 and not rising) or (directions[k] == -1 and rising):
                    continue
                if first < 0:
                    deriv(tb, xs, z, p, mode, t0, h, x0, w, n, fb)
                tk = tb if g_b[k] == 0.0 else locate(k, ta, x, k1, tb, xs, fb, armed[k], g_b[k],
                                                     z, p, mode, t0, h, x0, w, n, g_a)
                if tk < t_first or first < 0:
                    first, t_first = k, tk
            if first < 0:
                break
            if _ == MAX_EVENTS_PER_STEP:
                status = Status.EVENT_CAP
                break
            ok &= rk4(ta, x, t_first - ta, k1, z, p, mode, t0, h, x0, w, n, xe)
            x[:] = xe
            guards_at(t_first, x, z, p, mode, t0, h, x0, w, n, g_a)
            mode = jump(first, t_first, x, w[0], z, p, mode)
            n_events += 1
            slot = n_events % EVENT_WINDOW
            if t_first - times[slot] < EVENT_WINDOW / max_rate:
                status = Status.EVENT_CAP
            times[slot] = t_first
            if terminal[first]:
                status = Status.TERMINATED
            if status != Status.SUCCESS:
                break
            guards_at(t_first, x, z, p, mode, t0, h, x0, w, n, g_a)
            for k in range(n_guards):
                armed[k] = g_a[k]
            ta = t_first
            deriv(ta, x, z, p, mode, t0, h, x0, w, n, k1)
            # the guard that fired sits at zero: arm it with its sign a nudge later along the
            # new motion, so it cannot fire again at the reset point but sees the next crossing
            nudge = 1e-7 * h
            for i in range(nx):
                xe[i] = x[i] + nudge * k1[i]
            guards_at(ta + nudge, xe, z, p, mode, t0, h, x0, w, n, g_a)
            armed[first] = g_a[first]
        if status == Status.SUCCESS:
            x[:] = xs
            if n_guards > 0:
                for k in range(n_guards):
                    if not math.isnan(g_b[k]) and g_b[k] != 0.0 and not math.isnan(armed[k]):
                        armed[k] = g_b[k]
        if not ok:
            status = Status.DELAY_OUT_OF_RANGE
        for i in range(nx):
            if not math.isfinite(x[i]):
                status = Status.NON_FINITE
    return status, n_events, mode


@parallel
def run_ensemble(X, Z, M, P, keys, t0, h, n_steps, save_every, sample_every, max_lag, max_rate, chunk,
                 out_x, out_mode, status, n_events):
    """Every member, chunks of ``chunk`` members in parallel; results in place."""
    n = X.shape[0]
    shared = P.shape[0] == 1
    for c in numba.prange((n + chunk - 1) // chunk):
        for j in range(c * chunk, min(n, (c + 1) * chunk)):
            pj = P[0] if shared else P[j]
            st, ne, m = member(X[j], Z[j], M[j], pj, keys[j], t0, h, n_steps, save_every,
                               sample_every, max_lag, max_rate, out_x, out_mode, j)
            status[j], n_events[j], M[j] = st, ne, m
