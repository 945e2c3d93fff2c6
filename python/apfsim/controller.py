"""A Python controller for apfsim (docs/api.md, "A Python controller"): a function of the
owned robots' states that returns their control u, run through the controller plugin ABI
(include/apfsim/controller.h) as ctypes callbacks, at every evaluation of the right-hand
side (each RK4 stage), on every rank for the robots that rank owns.

    def gradient_law(state):
        return -state.gain * state.gradient()        # the built-in gradient law
    apfsim.Run(config, controller=gradient_law, ...)

The function gets a ControllerState and returns u as an array of shape (n_owned, d) (any
array-like of that shape; d = state.dimension, 2, or 3 in a 3-D run). An exception stops the run at that step (apfsim.Error with
code ERR_RUN on every rank, the exception's text in its message)."""
import ctypes
import traceback

import numpy as np

ABI_VERSION = 2  # APF_CONTROLLER_ABI_VERSION of include/apfsim/controller.h (2: the context's dimension)


class _Edge(ctypes.Structure):
    _fields_ = [("i", ctypes.c_int), ("j", ctypes.c_int), ("rest_length", ctypes.c_double)]


class _State(ctypes.Structure):
    """apf_controller_state, field for field"""
    _fields_ = [("time", ctypes.c_double), ("n_owned", ctypes.c_int), ("n_local", ctypes.c_int),
                ("owned_offset", ctypes.c_int), ("global_", ctypes.POINTER(ctypes.c_int64)),
                ("states", ctypes.POINTER(ctypes.c_double)), ("mass", ctypes.POINTER(ctypes.c_double)),
                ("n_edges", ctypes.c_int), ("edges", ctypes.POINTER(_Edge)), ("stiffness", ctypes.c_double),
                ("damping", ctypes.c_double)]


_GRADIENT = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_double),
                             ctypes.POINTER(ctypes.c_double))
_POTENTIAL = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_double))


class _Context(ctypes.Structure):
    """apf_controller_context, field for field (the settings helpers unused: c_void_p)"""
    _fields_ = [("abi_version", ctypes.c_int), ("user", ctypes.c_void_p), ("plugin", ctypes.c_char_p),
                ("rank", ctypes.c_int), ("n_ranks", ctypes.c_int), ("n_robots", ctypes.c_int64),
                ("gain", ctypes.c_double), ("friction", ctypes.c_double), ("t_start", ctypes.c_double),
                ("t_end", ctypes.c_double), ("step", ctypes.c_double), ("settings_file", ctypes.c_char_p),
                ("settings_line", ctypes.c_int), ("get_double", ctypes.c_void_p), ("get_int", ctypes.c_void_p),
                ("get_string", ctypes.c_void_p), ("get_vector", ctypes.c_void_p), ("gradient", _GRADIENT),
                ("potential", _POTENTIAL), ("message", ctypes.c_char * 1024), ("host", ctypes.c_void_p),
                ("dimension", ctypes.c_int)]


_INIT = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p)
_COMPUTE = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(_State), ctypes.POINTER(ctypes.c_double))
_DESTROY = ctypes.CFUNCTYPE(None, ctypes.c_void_p)


class Table(ctypes.Structure):
    """apf_controller_plugin: what apf_open_options.controller points to"""
    _fields_ = [("abi_version", ctypes.c_int), ("init", _INIT), ("compute", _COMPUTE), ("destroy", _DESTROY),
                ("user", ctypes.c_void_p)]


class ControllerState:
    """What the controller function sees at one evaluation (arrays valid during the call
    only, read-only views of apfsim's memory: copy what you keep).

    time        t of the evaluation (an RK4 stage: t_n + c_s h)
    indices     int64 (n_owned,): the owned robots' global indices, increasing
    dimension   the run's space: 2, or 3 (simulation.dimension = 3)
    q, v        (n_owned, dimension): their positions and velocities
    mass        (n_owned,)
    gradient(q=None)   grad phi at q (default: the robots' own positions), (n_owned, dimension),
                each row at that robot's own goal (the run's potential, potential.gradient)
    potential(q=None)  phi, (n_owned,)
    gain, friction     control.gain (k_f), control.damping (c: apfsim applies -c v itself)
    rank, n_ranks, n_robots, t_start, t_end, step
    local_indices, local_q, local_v   the same of every local robot: the owned ones at
                owned_offset .. owned_offset + n_owned, and their formation neighbours of
                other ranks (the ghosts)
    edges       int (n_edges, 2): the rank's formation edges as local indices (every edge
                with an owned end), rest_lengths (n_edges,), stiffness, damping (k_s, k_d)"""

    def __init__(self, context, state):
        self._context = context
        c = context.contents
        s = state.contents
        n, n_local, offset = s.n_owned, s.n_local, s.owned_offset
        d = self.dimension = c.dimension
        local = np.ctypeslib.as_array(s.states, shape=(n_local, 2 * d)) if n_local else np.zeros((0, 2 * d))
        local.flags.writeable = False
        self.time = s.time
        self.owned_offset = offset
        self.local_indices = np.ctypeslib.as_array(s.global_, shape=(n_local,)) if n_local else np.zeros(0, np.int64)
        self.local_q, self.local_v = local[:, 0:d], local[:, d:2 * d]
        self.indices = self.local_indices[offset:offset + n]
        self.q, self.v = self.local_q[offset:offset + n], self.local_v[offset:offset + n]
        self.mass = np.ctypeslib.as_array(s.mass, shape=(n,)) if n else np.zeros(0)
        if s.n_edges:
            edges = np.ctypeslib.as_array(s.edges, shape=(s.n_edges,))
            self.edges = np.column_stack([edges["i"], edges["j"]])
            self.rest_lengths = edges["rest_length"].copy()
        else:
            self.edges, self.rest_lengths = np.zeros((0, 2), int), np.zeros(0)
        self.stiffness, self.damping = s.stiffness, s.damping
        self.gain, self.friction = c.gain, c.friction
        self.rank, self.n_ranks, self.n_robots = c.rank, c.n_ranks, c.n_robots
        self.t_start, self.t_end, self.step = c.t_start, c.t_end, c.step

    def gradient(self, q=None):
        q = self.q if q is None else np.asarray(q, dtype=float)
        d = self.dimension
        grad = np.empty((len(self.indices), d))
        point, out = (ctypes.c_double * d)(), (ctypes.c_double * d)()
        helper = self._context.contents.gradient
        for l in range(len(grad)):
            for c in range(d):
                point[c] = q[l, c]
            helper(self._context, l, point, out)
            for c in range(d):
                grad[l, c] = out[c]
        return grad

    def potential(self, q=None):
        q = self.q if q is None else np.asarray(q, dtype=float)
        d = self.dimension
        point = (ctypes.c_double * d)()
        helper = self._context.contents.potential
        values = np.empty(len(self.indices))
        for l in range(len(values)):
            for c in range(d):
                point[c] = q[l, c]
            values[l] = helper(self._context, l, point)
        return values


def _fail(context, text):
    message = text.encode(errors="replace")[:1023]
    ctypes.memmove(ctypes.addressof(context.contents) + _Context.message.offset, message + b"\0", len(message) + 1)
    return 1


def make_table(function):
    """The controller table of a Python function, and the callbacks to keep alive with it."""

    def init(ctx):
        return 0

    def compute(ctx, state, u):
        context = ctypes.cast(ctx, ctypes.POINTER(_Context))
        try:
            view = ControllerState(context, state)
            n, d = len(view.indices), view.dimension
            result = np.asarray(function(view), dtype=float)
            if result.shape != (n, d):
                return _fail(context, f"the Python controller returned u of shape {result.shape}, expected ({n}, {d})")
            out = np.ctypeslib.as_array(u, shape=(n, d)) if n else np.zeros((0, d))
            out[...] = result
            return 0
        except BaseException as error:  # noqa: BLE001 - any exception stops the run with its text
            lines = traceback.format_exception_only(type(error), error)
            return _fail(context, "the Python controller raised " + "".join(lines).strip())

    def destroy(ctx):
        return None

    callbacks = (_INIT(init), _COMPUTE(compute), _DESTROY(destroy))
    table = Table(ABI_VERSION, callbacks[0], callbacks[1], callbacks[2], None)
    return table, callbacks
