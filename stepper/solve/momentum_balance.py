"""The momentum balance of free floating bodies after a step (Hairer, Lubich & Wanner, IV.4):
their frame velocities corrected so that their momenta change by exactly the trapezoidal impulse
of the applied loads. Newmark's rule conserves neither linear nor angular momentum on the
floating-frame equations; the planar (3 momenta) and the spatial (6) step loops share this
correction, the spatial one for a group of jointed bodies too (stepper.solve.spatial_step_kernel)."""
from stepper.runtime.compiled import kernel
from stepper.runtime.dense import solve_in_place


@kernel
def impulse_correction(A, rhs, rate, momentum, last_rate, dt):
    """The correction c with A c = momentum + dt/2 (last_rate + rate) - rhs into rhs (k), which
    holds the momenta at the new state on entry; A (k x k, overwritten by its factors) the momenta's
    change per unit of c. Then momentum is that target, the new step's, and last_rate the rate."""
    for i in range(momentum.size):
        target = momentum[i] + dt / 2 * (last_rate[i] + rate[i])
        rhs[i] = target - rhs[i]
        momentum[i] = target
        last_rate[i] = rate[i]
    solve_in_place(A, rhs)


@kernel
def balance_frame_velocities(Pi, v, rate, momentum, last_rate, dt, A, rhs):
    """v's first k entries (the frame velocities, k = momentum.size) corrected in place so that
    Pi v = momentum + dt/2 (last_rate + rate), Pi (k x n) the momenta's matrix over v at the new
    state; then momentum and last_rate become the new step's. ``A`` (k x k), ``rhs`` (k): workspace."""
    k = momentum.size
    for i in range(k):
        rhs[i] = Pi[i] @ v
        for j in range(k):
            A[i, j] = Pi[i, j]
    impulse_correction(A, rhs, rate, momentum, last_rate, dt)
    for i in range(k):
        v[i] += rhs[i]
