"""The Integrator: one velocity-Verlet step as kernel launches, and the CUDA graph cache.

One step (docs/model.md): half kick with the forces of t and drift (``kick_drift``), the device
clock to t + dt, the neighbour-list check with its conditional rebuild, every force at t + dt
with the mid-step velocities (``kernels.forces.compute``), the second half kick with the
blow-up checks (``kick``). On CUDA the step of each mode (vibrating, settling with a given drag)
is captured once in a graph and replayed; elsewhere, or if a capture fails, it is launched kernel
by kernel. The Integrator holds no physics state of its own: it launches on the model, state,
contacts and neighbour list it was given.
"""

from __future__ import annotations

import logging

import warp as wp

from .kernels import forces as kf
from .kernels import integrate as ki

log = logging.getLogger("warpdem")


class Integrator:
    """Launchers of the step over the parts of a simulation (all keyword arguments, SI units).

    model, state: kernels.state.ParticleModel / ParticleState; contacts: warpdem.contacts.Contacts;
    neighbors: warpdem.neighbors.NeighborList; walls, box: kernel records; pair_params,
    wall_params: kernels.contact_laws.InteractionParams; gravity: wp.vec3d [m/s^2]; clock: the
    device step counter; errors: kernels.errors.ErrorFlags; dt [s]; speed_limit [m/s];
    penetration_limit [radii]; use_graph: capture steps in CUDA graphs (CUDA devices only).
    """

    def __init__(self, *, model, state, contacts, neighbors, walls, box, pair_params, wall_params, gravity, clock,
                 errors, dt, speed_limit, penetration_limit, device, use_graph=True):
        self.model, self.state, self.contacts, self.neighbors = model, state, contacts, neighbors
        self.walls, self.box, self.pair_params, self.wall_params = walls, box, pair_params, wall_params
        self.gravity, self.clock, self.errors = gravity, clock, errors
        self.dt, self.speed_limit, self.penetration_limit = dt, speed_limit, penetration_limit
        self.device = device
        self.n = state.position.shape[0]
        self.uses_graph = bool(use_graph) and device.is_cuda
        self._graphs = {}

    def compute_forces(self, *, drive, history_dt, damping_rate=0.0, stats):
        """Neighbour-list update, then every force of t = clock dt; the history advances by ``history_dt`` [s]."""
        self.neighbors.update(self.state.position)
        kf.compute(
            model=self.model, state=self.state, walls=self.walls, box=self.box, pair_table=self.contacts.pairs,
            wall_table=self.contacts.walls, pair_params=self.pair_params, wall_params=self.wall_params,
            drive=drive, gravity=self.gravity, damping_rate=damping_rate, dt=self.dt, history_dt=history_dt,
            clock=self.clock, penetration_limit=self.penetration_limit, errors=self.errors, stats=stats,
            device=self.device,
        )

    def launch_step(self, *, drive, damping_rate, stats):
        """The launches of one step (also what a graph captures)."""
        m, st, dev = self.model, self.state, self.device
        wp.launch(ki.kick_drift, self.n, inputs=[m, st, self.dt, drive, self.clock, stats], device=dev)
        wp.launch(ki.advance_clock, 1, inputs=[self.clock], device=dev)
        self.compute_forces(drive=drive, history_dt=self.dt, damping_rate=damping_rate, stats=stats)
        wp.launch(ki.kick, self.n, inputs=[m, st, self.dt, self.speed_limit, self.clock, self.errors], device=dev)

    def advance(self, steps: int, *, drive, damping_rate, stats, mode, chunk: int, after_chunk):
        """Run ``steps`` steps in chunks of at most ``chunk``; ``after_chunk(k)`` follows each chunk of k steps.

        ``mode`` keys the graph cache (one captured step per drive, drag and statistics mode).
        """
        graph, ran = self._graph_for(mode, drive, damping_rate, stats) if self.uses_graph and steps else (None, 0)
        done = 0
        while done < steps:
            k = min(chunk, steps - done)
            for _ in range(k - ran):
                if graph is not None:
                    wp.capture_launch(graph)
                else:
                    self.launch_step(drive=drive, damping_rate=damping_rate, stats=stats)
            ran = 0
            done += k
            after_chunk(k)

    def _graph_for(self, mode, drive, damping_rate, stats):
        """(captured step for this mode or None if capture fails here, steps it already ran: 0 or 1)."""
        graph = self._graphs.get(mode)
        if graph is not None:
            return graph, 0
        try:
            # modules are loaded before capturing (Warp's default), none compiles inside the capture
            with wp.ScopedCapture(device=self.device) as capture:
                self.launch_step(drive=drive, damping_rate=damping_rate, stats=stats)
            wp.capture_launch(capture.graph)  # instantiate (and run) once: this is where it can fail
        except Exception as exc:  # noqa: BLE001 - any capture failure falls back to plain launches
            log.warning("CUDA graph capture failed (%s); falling back to kernel-by-kernel launches", exc)
            self.uses_graph = False
            # the failed launch ran nothing; the capture itself launched nothing either
            return None, 0
        self._graphs[mode] = capture.graph
        return capture.graph, 1  # instantiating it ran one step
