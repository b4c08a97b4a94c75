"""The momentum balance of a free floating body after a step (Hairer, Lubich & Wanner, IV.4):
its frame velocities corrected so that its momenta change by exactly the trapezoidal impulse of
the loads. Newmark's rule conserves neither linear nor angular momentum on the floating-frame
equations; the planar (3 momenta) and the spatial (6) step loops share this correction."""
from stepper.runtime.compiled import kernel
from stepper.runtime.dense import solve_in_place


@kernel
def balance_frame_velocities(Pi, v, rate, momentum, last_rate, dt, A, rhs):
    """v's first k entries (the frame velocities, k = momentum.size) corrected in place so that
    Pi v = momentum + dt/2 (last_rate + rate), Pi (k x n) the momenta's matrix over v at the new
    state; then momentum and last_rate become the new step's. ``A`` (k x k), ``rhs`` (k): workspace."""
    k = momentum.size
    for i in range(k):
        rhs[i] = momentum[i] + dt / 2 * (last_rate[i] + rate[i]) - Pi[i] @ v
        for j in range(k):
            A[i, j] = Pi[i, j]
    solve_in_place(A, rhs)
    for i in range(k):
        v[i] += rhs[i]
    for i in range(k):
        momentum[i] = Pi[i] @ v
        last_rate[i] = rate[i]
