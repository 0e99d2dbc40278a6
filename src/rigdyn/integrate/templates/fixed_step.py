"""Compiled fixed-step RK4 for one member at a time, with guard crossings located inside a step.

A step of size h from t_a: RK4 to t_b; if a guard changed sign (in its declared direction) the
crossing is located on the cubic Hermite interpolant of (x_a, f_a, x_b, f_b) by the Illinois method,
the state at the crossing is recomputed by an RK4 sub-step of length t* - t_a, the guard's reset is
applied and the rest of the step is integrated in the new mode, so members stay on the common grid.
The guard that fired is re-armed as in the adaptive integrator (``templates/adaptive.py``): with
its value a nudge (1e-7 steps) later along the new motion, here from an RK4 sub-step, and bracketed
from there; a guard that crosses again in its direction within the nudge ends the member with
``EVENT_CAP``.
Delayed states are read from a ring buffer of grid values and derivatives (cubic Hermite), which keeps
RK4's fourth order when every lag is at least one step; a lag of 0 reads the present state.

Work that gives nothing new is skipped, without changing what is computed:

* the guards at the start of a step are those at the end of the previous one (same time, state,
  mode and discrete state), unless a sample has just changed the discrete state;
* where the inputs read the state only through its delayed copies (``inputs_read_state`` False:
  an actuator delay, a zero-order hold) and no lag is 0, they are computed once per time point: once for the two
  mid-step stages, and the end-of-step inputs serve the guards there and the next step's first stage
  (the end time t_a + (t_b - t_a) may differ from t_b in the last bit);
* where the inputs ignore the delayed states (``inputs_read_delays`` False), the delays are looked up
  only for ``sample`` (and for the vector field of modes that read them, ``rhs_reads_delays``);
* delays that all read one constant lag, the same parameter (``shared_lag_index``), are located on
  the ring once for all.

Constant lags are values read from ``p`` (see ``rigdyn.integrate.assemble``), so a new lag runs on
the same compiled code; the ring holds ``max_lag`` seconds, computed from the values of each run.

Reducers (``rigdyn.integrate.reducers``) are rows of an integer table over one accumulator row per
member: ``reduce_point`` updates those that sample a grid point, ``reduce_event`` those that count
events or time in modes; the trajectory is stored only when ``save_every`` > 0.

``run_chunk`` runs ``integrate`` over one chunk of members; chunks run side by side on threads.
"""

# A template: rigdyn.integrate.assemble prepends, for one system, the dispatch functions (rhs,
# guard_conditions, jump, lags), the system's kernels (inputs, sample, history), constants
# (n_states, directions, terminal, n_guards, n_delays, n_inputs, delay_states, has_sample,
# shared_lag_index, rhs_reads_delays, inputs_read_state, inputs_read_delays) and the decorators
# lean and glue with copy(src, dst); the Custom reducer's kernel custom_reducer;
# rigdyn.core.codegen binds the decorators jit and inline and compiles the file once per
# system structure.
#
# Cost model of the step loop, which decides the decorators. run_chunk() allocates the buffers (@jit);
# everything it runs after that is compiled without numba's reference counting (@lean, @glue): a
# call otherwise increments and decrements the count of each array argument, atomic operations that
# cost several times the arithmetic of a step. The small functions that pass the buffers around
# (@glue) are inlined by LLVM into integrate(), since a call copies every buffer's descriptor; a
# system's kernel that leaves forceinline unset takes it from the glue function it is first compiled
# from, and kernels declare it (see rigdyn.core.system) so that LLVM inlines them whatever the order.
# ruff: noqa: F821

from collections import namedtuple

from rigdyn.integrate.numerics import (EVENT_WINDOW, MAX_EVENTS_PER_STEP, REDUCE_CUSTOM, REDUCE_EVENTS, REDUCE_LAST,
                                       REDUCE_MODE_TIME, REDUCE_SPECTRUM, REDUCE_WINDOW, ROOT_ITERATIONS, ROOT_RTOL,
                                       hermite)

# The buffers of one member (allocated once by run_chunk()).
#   u, xd, lag, hist: inputs, delayed states, lags [s], history state, for one time point
#   u_mid, u_end: the inputs at mid-step and at the step's end (inputs_read_state False)
#   ring_x, ring_f: grid states and derivatives, row n % size for step n
#   k: RK4 stages k1..k4 (rows 0..3); tmp: the stage state
#   fb, xs, xe: derivative at the step's end, state there, state at a crossing
#   g_a, g_b, armed: guards at the step's start (and scratch), at its end, and their armed signs
#   arm_t: the time [s] from which a guard that has just fired is armed (-inf: at every step start)
#   times: the times of the last EVENT_WINDOW events
#   inputs_once: [True] where the inputs are computed once per time point (see the module docstring)
Work = namedtuple("Work", "u xd lag hist u_mid u_end ring_x ring_f k tmp fb xs xe g_a g_b armed arm_t times "
                          "inputs_once")


@jit
def new_work(nx, size):
    nd, ng, nu = max(n_delays, 1), max(n_guards, 1), n_inputs
    return Work(np.zeros(nu), np.zeros(nd), np.zeros(nd), np.zeros(nx), np.zeros(nu), np.zeros(nu),
                np.zeros((size, nx)), np.zeros((size, nx)), np.empty((4, nx)), np.empty(nx), np.empty(nx),
                np.empty(nx), np.empty(nx), np.empty(ng), np.empty(ng), np.full(ng, np.nan),
                np.full(ng, -np.inf), np.full(EVENT_WINDOW, -np.inf), np.zeros(1, dtype=np.bool_))


@glue
def ring_slot(s, t0, h, newest, size):
    """Where the time s lies among the grid points, s = t0 + (m + th) h, and whether the ring holds
    that interval (False when s reaches into the step being taken or has left the ring)."""
    pos = (s - t0) / h
    m = int(math.floor(pos + 1e-9))
    th = max(pos - m, 0.0)
    held = not (m > newest or (m == newest and th > 1e-9) or newest - m >= size - 1)
    return m, th, held


@glue
def ring_value(m, th, h, newest, w, j):
    """State j at t0 + (m + th) h: the grid value, or the cubic Hermite interpolant of an interval."""
    size = w.ring_x.shape[0]
    if m == newest:
        return w.ring_x[m % size, j]
    a0, a1 = m % size, (m + 1) % size
    return hermite(th, h, w.ring_x[a0, j], w.ring_f[a0, j], w.ring_x[a1, j], w.ring_f[a1, j])


@glue
def hermite_weights(th, dt):
    """The weights of y0, f0, y1, f1 in hermite(th, dt, y0, f0, y1, f1), rounded as it rounds them."""
    th2 = th * th
    th3 = th2 * th
    return 2 * th3 - 3 * th2 + 1, (th3 - 2 * th2 + th) * dt, -2 * th3 + 3 * th2, (th3 - th2) * dt


@glue
def delayed_shared(s, t0, h, x0, p, w, newest):
    """Fill w.xd when every delay reads the time s (one shared lag): the interval and the
    interpolation weights are found once for all."""
    if s <= t0:
        history(s, t0, x0, p, w.hist)
        for i in range(n_delays):
            w.xd[i] = w.hist[delay_states[i]]
        return True
    size = w.ring_x.shape[0]
    m, th, held = ring_slot(s, t0, h, newest, size)
    if not held:
        return False
    a0, a1 = m % size, (m + 1) % size
    if m == newest:
        for i in range(n_delays):
            w.xd[i] = w.ring_x[a0, delay_states[i]]
        return True
    c0, c1, c2, c3 = hermite_weights(th, h)
    for i in range(n_delays):
        j = delay_states[i]
        w.xd[i] = c0 * w.ring_x[a0, j] + c1 * w.ring_f[a0, j] + c2 * w.ring_x[a1, j] + c3 * w.ring_f[a1, j]
    return True


@glue
def delayed_each(t, y, z, p, t0, h, x0, w, newest):
    """Fill w.xd with the delayed states at t, each at its own lag; False if a lag reaches into
    the current step."""
    lags(t, y, z, p, w.lag)
    for i in range(n_delays):
        s = t - w.lag[i]
        j = delay_states[i]
        if w.lag[i] == 0.0:  # a lag of 0 reads the present state
            w.xd[i] = y[j]
            continue
        if s <= t0:
            history(s, t0, x0, p, w.hist)
            w.xd[i] = w.hist[j]
            continue
        m, th, held = ring_slot(s, t0, h, newest, w.ring_x.shape[0])
        if not held:
            return False
        w.xd[i] = ring_value(m, th, h, newest, w, j)
    return True


@glue
def delayed_shared_lag(t, y, z, p, t0, h, x0, w, newest):
    """delayed_each() when every delay reads the one constant lag p[shared_lag_index]."""
    if p[shared_lag_index] == 0.0:  # a lag of 0 reads the present state
        for i in range(n_delays):
            w.xd[i] = y[delay_states[i]]
        return True
    return delayed_shared(t - p[shared_lag_index], t0, h, x0, p, w, newest)


@glue
def no_delays(t, y, z, p, t0, h, x0, w, newest):
    return True


# the lookup this system needs, chosen here so that numba compiles only that one
delayed = no_delays if n_delays == 0 else delayed_shared_lag if shared_lag_index >= 0 else delayed_each


@glue
def input_values(t, y, z, p, t0, h, x0, w, newest, u):
    """The inputs at (t, y) into u (with the delayed states they read); False as for delayed()."""
    ok = delayed(t, y, z, p, t0, h, x0, w, newest) if inputs_read_delays else True
    inputs(t, y, w.xd, z, p, u)
    return ok


@glue
def stage_inputs(t, y, z, p, t0, h, x0, w, newest, u):
    """The inputs at (t, y) into u, the delayed states into w.xd where the inputs or the vector field
    read them; False as for delayed()."""
    ok = delayed(t, y, z, p, t0, h, x0, w, newest) if inputs_read_delays or rhs_reads_delays else True
    inputs(t, y, w.xd, z, p, u)
    return ok


@glue
def deriv(t, y, z, p, mode, t0, h, x0, w, newest, u, out):
    """The vector field at (t, y) into out, with stage_inputs(); False as for delayed()."""
    ok = stage_inputs(t, y, z, p, t0, h, x0, w, newest, u)
    rhs(t, y, w.xd, u, p, mode, out)
    return ok


@glue
def guards_at(t, y, z, p, mode, t0, h, x0, w, newest, g):
    input_values(t, y, z, p, t0, h, x0, w, newest, w.u)
    guard_conditions(t, y, w.u, z, p, mode, g)


@glue
def inputs_once(w):
    """Whether this member's inputs are computed once per time point (see the module docstring):
    the constant lets LLVM drop the test where the inputs read the state."""
    return not inputs_read_state and w.inputs_once[0]


@glue
def rk4(t, y, dt, z, p, mode, t0, h, x0, w, newest, out):
    """RK4 from (t, y) over dt with w.k[0] = f(t, y); the last stage's inputs stay in w.u_end."""
    # explicit loops: array expressions would allocate a temporary at every stage; one loop over
    # the stages, and one vector field call in it whatever the inputs: the field is inlined once
    nx = n_states  # a constant: LLVM unrolls and vectorises the loops over the state
    ok = True
    for s in range(1, 4):
        c = 1.0 if s == 3 else 0.5
        for i in range(nx):
            w.tmp[i] = y[i] + c * dt * w.k[s - 1, i]
        u = w.u_end if s == 3 else w.u_mid
        if not (s == 2 and inputs_once(w)):  # else stage 1's serve at t + dt/2
            ok &= stage_inputs(t + c * dt, w.tmp, z, p, t0, h, x0, w, newest, u)
        rhs(t + c * dt, w.tmp, w.xd, u, p, mode, w.k[s])
    for i in range(nx):
        out[i] = y[i] + (dt / 6.0) * (w.k[0, i] + 2.0 * w.k[1, i] + 2.0 * w.k[2, i] + w.k[3, i])
    return ok


@glue
def guards_at_end(t, y, z, p, mode, t0, h, x0, w, newest, g):
    """Guards at the end of an RK4 step just taken to (t, y): its last inputs serve when they do
    not depend on the state."""
    u = w.u_end
    if not inputs_once(w):
        input_values(t, y, z, p, t0, h, x0, w, newest, w.u)
        u = w.u
    guard_conditions(t, y, u, z, p, mode, g)


@glue
def arm(g, w, t):
    """Guards armed with their sign at the start t of a step (NaN: inactive; 0: keep the last sign),
    but for one that fired less than a nudge ago, which keeps the value it was armed with."""
    for k in range(n_guards):
        if w.arm_t[k] > t:
            continue
        if math.isnan(g[k]):
            w.armed[k] = np.nan
        elif g[k] != 0.0:
            w.armed[k] = g[k]


@glue
def crosses(k, g_end, g_armed):
    """Whether guard k, armed with sign g_armed, has crossed zero in its direction by g_end."""
    if math.isnan(g_end) or math.isnan(g_armed) or g_armed == 0.0:
        return False
    if g_end != 0.0 and (g_end > 0.0) == (g_armed > 0.0):
        return False
    rising = g_armed < 0.0
    return not ((directions[k] == 1 and not rising) or (directions[k] == -1 and rising))


@glue
def any_crossing(w, tb):
    for k in range(n_guards):
        if w.arm_t[k] < tb and crosses(k, w.g_b[k], w.armed[k]):
            return True
    return False


@glue
def reduce_point(n, t, x, u, z, p, mode, table, freqs, acc, custom):
    """Every reducer that samples grid point n (time t [s], state x, inputs u)."""
    for r in range(table.shape[0]):
        kind, var, every, first, last, o, size, fo = (table[r, 0], table[r, 1], table[r, 2], table[r, 3],
                                                      table[r, 4], table[r, 5], table[r, 6], table[r, 7])
        if kind == REDUCE_EVENTS or kind == REDUCE_MODE_TIME or n < first or n > last or n % every != 0:
            continue
        if kind == REDUCE_CUSTOM:
            custom_reducer(t, x, u, z, p, mode, custom)
            continue
        v = x[var] if var < n_states else u[var - n_states]
        if kind == REDUCE_WINDOW:  # min and max keep a NaN, as numpy's do
            if v < acc[o] or math.isnan(v):
                acc[o] = v
            if v > acc[o + 1] or math.isnan(v):
                acc[o + 1] = v
            acc[o + 2] += v
            acc[o + 3] += v * v
            acc[o + 4] += 1.0
        elif kind == REDUCE_LAST:
            taken = int(acc[o])
            acc[o + 1 + taken % size] = v
            acc[o] = taken + 1
        elif kind == REDUCE_SPECTRUM:
            acc[o] += 1.0
            acc[o + 1] += v
            for i in range(size):
                c, s = math.cos(freqs[fo + i] * t), math.sin(freqs[fo + i] * t)
                b = o + 2 + 4 * i
                acc[b] += v * c
                acc[b + 1] += v * s
                acc[b + 2] += c
                acc[b + 3] += s


@glue
def reduce_event(k, tk, old, t0, h, table, acc):
    """The reducers that count guard k's crossing at tk [s] and the time in mode old until then;
    k = -1 only closes the time in the mode a member ends in."""
    for r in range(table.shape[0]):
        kind, o = table[r, 0], table[r, 5]
        start, end = t0 + table[r, 3] * h, t0 + table[r, 4] * h
        if kind == REDUCE_EVENTS and k >= 0 and start <= tk <= end:
            acc[o + k] += 1.0
        elif kind == REDUCE_MODE_TIME:
            a, b = max(acc[o], start), min(tk, end)
            if b > a:
                acc[o + 1 + old] += b - a
            acc[o] = tk


@lean
def deriv_call(t, y, z, p, mode, t0, h, x0, w, newest, u, out):
    """deriv() as a call, for the event path (numba inlines @glue at every call site)."""
    return deriv(t, y, z, p, mode, t0, h, x0, w, newest, u, out)


@lean
def guards_call(t, y, z, p, mode, t0, h, x0, w, newest, g):
    """guards_at() as a call, for the event path and the first step."""
    guards_at(t, y, z, p, mode, t0, h, x0, w, newest, g)


@lean
def rk4_call(t, y, dt, z, p, mode, t0, h, x0, w, newest, out):
    """rk4() as a call, for the sub-step to a crossing."""
    return rk4(t, y, dt, z, p, mode, t0, h, x0, w, newest, out)


@lean
def locate(k, ta, xa, fa, tb, xb, fb, lo, glo, ghi, z, p, mode, t0, h, x0, w, newest, g):
    """Crossing time of guard k in (lo, tb] (ta <= lo: where glo was taken) on the Hermite
    interpolant over (ta, tb) (Illinois method)."""
    hi = tb
    dt = tb - ta
    side = 0
    for _ in range(ROOT_ITERATIONS):
        if hi - lo <= ROOT_RTOL * max(1.0, abs(hi)):
            break
        tm = (lo * ghi - hi * glo) / (ghi - glo)
        if not (lo < tm < hi):
            tm = 0.5 * (lo + hi)
        for i in range(xa.shape[0]):
            w.tmp[i] = hermite((tm - ta) / dt, dt, xa[i], fa[i], xb[i], fb[i])
        guards_call(tm, w.tmp, z, p, mode, t0, h, x0, w, newest, g)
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


@lean
def first_crossing(ta, x, tb, z, p, mode, t0, h, x0, w, newest):
    """The guard that crosses first in (ta, tb] in its direction, and when: (-1, tb) if none."""
    first, t_first = np.int64(-1), tb
    for k in range(n_guards):
        if w.arm_t[k] >= tb or not crosses(k, w.g_b[k], w.armed[k]):
            continue
        if first < 0:
            deriv_call(tb, w.xs, z, p, mode, t0, h, x0, w, newest, w.u, w.fb)
        # a guard armed after a reset inside (ta, tb) is bracketed from where it was armed
        tk = tb if w.g_b[k] == 0.0 else locate(k, ta, x, w.k[0], tb, w.xs, w.fb, max(ta, w.arm_t[k]), w.armed[k],
                                               w.g_b[k], z, p, mode, t0, h, x0, w, newest, w.g_a)
        if tk < t_first or first < 0:
            first, t_first = k, tk
    return first, t_first


@lean
def take_event(k, tk, ta, x, z, p, mode, t0, h, x0, w, newest, max_rate, n_events, table, acc):
    """Integrate from ta to guard k's crossing at tk, apply its jump and re-arm the guards.

    Returns (delays ok, status, mode, events so far); x and w.k[0] then hold the state and the
    field just after the jump."""
    ok = rk4_call(ta, x, tk - ta, z, p, mode, t0, h, x0, w, newest, w.xe)
    copy(w.xe, x)
    post = 1.0 if w.armed[k] < 0.0 else -1.0  # the side of the guard the crossing went to
    guards_call(tk, x, z, p, mode, t0, h, x0, w, newest, w.g_a)
    old = mode
    mode = jump(k, tk, x, w.u, z, p, mode)
    n_events += 1
    reduce_event(k, tk, old, t0, h, table, acc)
    status = Status.SUCCESS
    slot = n_events % EVENT_WINDOW
    if tk - w.times[slot] < EVENT_WINDOW / max_rate:
        status = Status.EVENT_CAP
    w.times[slot] = tk
    if terminal[k]:
        status = Status.TERMINATED
    if status != Status.SUCCESS:
        return ok, status, mode, n_events
    guards_call(tk, x, z, p, mode, t0, h, x0, w, newest, w.g_a)
    for j in range(n_guards):
        if w.arm_t[j] <= tk:
            w.armed[j] = w.g_a[j]
    deriv_call(tk, x, z, p, mode, t0, h, x0, w, newest, w.u, w.k[0])
    if math.isnan(w.g_a[k]):
        w.armed[k], w.arm_t[k] = np.nan, -np.inf
        return ok, status, mode, n_events
    # the guard that fired sits at zero, up to the root tolerance past it: armed with its value a
    # nudge later along the new motion, from where its crossings are bracketed (see
    # templates/adaptive.py); first order for the direction it leaves in, RK4 for where it is
    nudge = 1e-7 * h
    for i in range(x.shape[0]):
        w.xe[i] = x[i] + nudge * w.k[0][i]
    guards_call(tk + nudge, w.xe, z, p, mode, t0, h, x0, w, newest, w.g_a)
    leaves = w.g_a[k] != 0.0 and (w.g_a[k] > 0.0) != (post > 0.0)
    ok &= rk4_call(tk, x, nudge, z, p, mode, t0, h, x0, w, newest, w.xe)
    guards_call(tk + nudge, w.xe, z, p, mode, t0, h, x0, w, newest, w.g_a)
    back = w.g_a[k] == 0.0 or (w.g_a[k] > 0.0) == (post > 0.0)
    if leaves and back:  # crossed again, in its direction, within the nudge: unresolvable
        return ok, Status.EVENT_CAP, mode, n_events
    w.armed[k], w.arm_t[k] = w.g_a[k], tk + nudge
    return ok, status, mode, n_events


@lean
def integrate(x, z, mode, p, key, t0, h, n_steps, save_every, sample_every, max_rate, out_x, out_mode, j,
              x0, w, table, freqs, acc, custom):
    """The steps of member j from x (in place, x0 its initial copy), its reducers' accumulators acc
    and custom updated; returns (status, events, mode)."""
    nx = n_states  # a constant: LLVM unrolls and vectorises the loops over the state
    size = w.ring_x.shape[0]
    # typed int64 from the start: a literal 0 would have numba compile take_event once for it too
    n_events = np.int64(0)
    status = Status.SUCCESS
    # inputs that read the state through delayed copies only are computed once per time point, unless
    # a lag is 0 (its delayed copy is the present state)
    once = not inputs_read_state
    if once and n_delays > 0:
        lags(t0, x, z, p, w.lag)
        for i in range(n_delays):
            if w.lag[i] == 0.0:
                once = False
    w.inputs_once[0] = once
    # the ring row of step n (n % size) and the steps to the next save, counted rather than divided
    row, to_save = 0, 0
    reducing = table.shape[0] > 0
    t_reached = t0  # the last grid time reached with a good state
    for n in range(n_steps + 1):
        t = t0 + n * h
        if save_every > 0 and to_save == 0:
            for i in range(nx):
                out_x[n // save_every, j, i] = x[i]
            out_mode[n // save_every, j] = mode
            to_save = save_every
        to_save -= 1
        if n == n_steps or status != Status.SUCCESS:
            if reducing:  # this point's inputs, which the step loop below has not computed
                for i in range(nx):
                    w.ring_x[row, i] = x[i]
                input_values(t, x, z, p, t0, h, x0, w, n, w.u)
                reduce_point(n, t, x, w.u, z, p, mode, table, freqs, acc, custom)
                if status == Status.SUCCESS:
                    t_reached = t
            break
        t_reached = t
        for i in range(nx):
            w.ring_x[row, i] = x[i]
        sampling = has_sample and n % sample_every == 0
        ok = True
        if sampling:
            ok = delayed(t, x, z, p, t0, h, x0, w, n)
            sample(n // sample_every, t, x, w.xd, z, p, key)
        if n > 0 and inputs_once(w) and not sampling:
            copy(w.u_end, w.u)  # the inputs (and w.xd) at t are the last step's end values
        else:
            ok &= stage_inputs(t, x, z, p, t0, h, x0, w, n, w.u)
        rhs(t, x, w.xd, w.u, p, mode, w.k[0])
        for i in range(nx):
            w.ring_f[row, i] = w.k[0][i]
        if reducing:
            reduce_point(n, t, x, w.u, z, p, mode, table, freqs, acc, custom)
        if n_guards > 0:
            if n == 0 or sampling:
                guards_call(t, x, z, p, mode, t0, h, x0, w, n, w.g_a)
                arm(w.g_a, w, t)
            else:  # the guards here are those at the last step's end
                arm(w.g_b, w, t)
        ta, tb = t, t0 + (n + 1) * h
        for _ in range(MAX_EVENTS_PER_STEP + 1):
            ok &= rk4(ta, x, tb - ta, z, p, mode, t0, h, x0, w, n, w.xs)
            if n_guards == 0:
                break
            guards_at_end(tb, w.xs, z, p, mode, t0, h, x0, w, n, w.g_b)
            if not any_crossing(w, tb):
                break
            if _ == MAX_EVENTS_PER_STEP:
                status = Status.EVENT_CAP
                break
            first, t_first = first_crossing(ta, x, tb, z, p, mode, t0, h, x0, w, n)
            event_ok, status, mode, n_events = take_event(first, t_first, ta, x, z, p, mode, t0, h, x0, w, n,
                                                          max_rate, n_events, table, acc)
            ok &= event_ok
            if status != Status.SUCCESS:
                break
            ta = t_first
        if status == Status.SUCCESS:
            copy(w.xs, x)
        if not ok:
            status = Status.DELAY_OUT_OF_RANGE
        for i in range(nx):
            if not math.isfinite(x[i]):
                status = Status.NON_FINITE
        row = row + 1 if row + 1 < size else 0
    if reducing:
        reduce_event(np.int64(-1), t_reached, mode, t0, h, table, acc)  # (int64: see n_events)
    return status, n_events, mode


@jit
def run_chunk(c, X, Z, M, P, keys, t0, h, n_steps, save_every, sample_every, max_lag, max_rate, chunk,
              out_x, out_mode, status, n_events, table, freqs, acc, custom):
    """Members c chunk .. (c + 1) chunk - 1, each with buffers of its own (the ring holds max_lag [s] of
    steps) through integrate(); results (and the reducers' accumulator rows acc, custom) in place.
    Chunks run side by side on threads (``rigdyn.core.threads.run_blocks``)."""
    # One function, not a per-member one under it: numba optimises each compiled function together with
    # everything it calls, so every level above integrate() costs a pass over the whole step loop.
    n = X.shape[0]
    shared = P.shape[0] == 1
    size = int(math.ceil(max_lag / h)) + 3 if n_delays > 0 else 2
    for j in range(c * chunk, min(n, (c + 1) * chunk)):
        pj = P[0] if shared else P[j]
        x = X[j]
        st, ne, m = integrate(x, Z[j], M[j], pj, keys[j], t0, h, n_steps, save_every, sample_every, max_rate, out_x,
                              out_mode, j, x.copy(), new_work(n_states, size), table, freqs, acc[j], custom[j])
        status[j], n_events[j], M[j] = st, ne, m
