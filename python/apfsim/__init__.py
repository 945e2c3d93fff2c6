"""apfsim from Python: a run of the simulator on an mpi4py communicator, stepped and read
between the steps (docs/api.md, "Python"). A thin ctypes layer over the C API's shared
library libapfsim (include/apfsim/apfsim.h): no compiler needed, the same files as the
executable's run.

    from mpi4py import MPI
    import apfsim
    with apfsim.Run("configs/case2_navigation.cfg", overrides=["simulation.steps=32000"],
                    output_dir="out/py", overwrite=True, quiet=True) as run:
        while run.step_index < run.last_step:
            run.step(1000)
            xy = run.positions          # owned robots x 2, global index order, no copy
        print(run.metrics["centroid_distance"])

The library is found, in this order: the path in the environment variable APFSIM_LIBRARY;
libapfsim.so of this source tree's build (build/release, then build/*/); the system's
loader (an installed prefix on LD_LIBRARY_PATH or in ld.so's cache: libapfsim.so.0).
libapfsim and mpi4py must use the same MPI library (Open MPI or MPICH)."""
import ctypes
import glob
import os
import pathlib

import numpy as np
from mpi4py import MPI

from . import controller as _controller
from .controller import ControllerState

__all__ = ["Run", "Error", "ControllerState", "version", "library_path"]

# apf_status (apfsim.h), by value
STATUS_NAMES = {0: "APF_SUCCESS", 1: "APF_ERR_ARGUMENT", 2: "APF_ERR_CONFIG", 3: "APF_ERR_RUN",
                4: "APF_ERR_STOPPED", 5: "APF_ERR_STATE", 6: "APF_ERR_MEMORY", 7: "APF_ERR_MPI"}
SUCCESS, ERR_ARGUMENT, ERR_CONFIG, ERR_RUN, ERR_STOPPED, ERR_STATE, ERR_MEMORY, ERR_MPI = range(8)
STATE_PER_ROBOT = 4  # APF_STATE_PER_ROBOT: x, y, vx, vy (in the plane; 2 x Run.dimension)
INPUT_PER_ROBOT = 2  # APF_INPUT_PER_ROBOT: an external force (x, y) (in the plane; Run.dimension)


class Error(Exception):
    """A failed call of the library: code (an apf_status value, e.g. apfsim.ERR_CONFIG),
    name ("APF_ERR_CONFIG") and text, the library's messages, one a line, as the
    executable prints them ("apfsim: error: FILE:LINE: KEY: expected ..., got ...").
    A collective call fails with the same code and text on every rank."""

    def __init__(self, code, text, call=""):
        self.code = code
        self.name = STATUS_NAMES.get(code, f"status {code}")
        self.text = text
        self.call = call
        where = f"{call}: " if call else ""
        super().__init__(f"{where}{self.name}" + (f"\n{text.rstrip()}" if text.strip() else ""))


class _Metrics(ctypes.Structure):
    """apf_metrics, field for field"""
    _fields_ = [("step", ctypes.c_long), ("steps_done", ctypes.c_long), ("time", ctypes.c_double),
                ("centroid", ctypes.c_double * 2), ("centroid_distance", ctypes.c_double),
                ("max_formation_error", ctypes.c_double), ("min_obstacle_clearance", ctypes.c_double),
                ("min_workspace_clearance", ctypes.c_double), ("min_robot_separation", ctypes.c_double),
                ("robot_contacts", ctypes.c_int64), ("saturated_stages", ctypes.c_int64),
                ("time_done", ctypes.c_double), ("safety_on", ctypes.c_int),
                ("safety_filtered_stages", ctypes.c_int64), ("safety_saturated_stages", ctypes.c_int64),
                ("safety_infeasible_stages", ctypes.c_int64), ("safety_min_h", ctypes.c_double),
                ("centroid_z", ctypes.c_double)]


class _OpenOptions(ctypes.Structure):
    """apf_open_options"""
    _fields_ = [("output_dir", ctypes.c_char_p), ("overwrite", ctypes.c_int), ("quiet", ctypes.c_int),
                ("controller", ctypes.POINTER(_controller.Table)), ("no_files", ctypes.c_int)]


def _comm_type():
    """The C type of MPI_Comm in the MPI that mpi4py uses: Open MPI's is a pointer to a
    struct, MPICH's (and its derivatives') an int. mpi4py's MPI._sizeof gives its size."""
    size = MPI._sizeof(MPI.Comm)
    if size == ctypes.sizeof(ctypes.c_void_p) and size != ctypes.sizeof(ctypes.c_int):
        return ctypes.c_void_p
    if size == ctypes.sizeof(ctypes.c_int):
        return ctypes.c_int
    raise ImportError(f"apfsim: MPI_Comm of {MPI.get_vendor()[0]} has size {size}: neither a pointer nor an int")


def _candidates():
    """the places searched for libapfsim, in order (see the module's text)"""
    if os.environ.get("APFSIM_LIBRARY"):
        yield os.environ["APFSIM_LIBRARY"]
        return  # an explicit choice that fails is an error, not a fall-through
    root = pathlib.Path(__file__).resolve().parents[2]
    yield str(root / "build" / "release" / "libapfsim.so")
    yield from sorted(glob.glob(str(root / "build" / "*" / "libapfsim.so")))
    yield "libapfsim.so.0"


def _load():
    tried = []
    for path in _candidates():
        if os.sep in path and not os.path.exists(path):
            tried.append(f"{path} (missing)")
            continue
        try:
            return ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL), path
        except OSError as error:
            tried.append(f"{path} ({error})")
    raise ImportError("apfsim: libapfsim not found; set APFSIM_LIBRARY to its path, or build it "
                      "(cmake --build --preset release). Tried: " + "; ".join(tried))


_lib, library_path = _load()
_Comm = _comm_type()
_run_p = ctypes.c_void_p
_char_pp = ctypes.POINTER(ctypes.c_char_p)


def _declare(name, restype, *argtypes):
    function = getattr(_lib, name)
    function.restype = restype
    function.argtypes = list(argtypes)
    return function


_version = _declare("apf_version", ctypes.c_char_p, ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_int),
                    ctypes.POINTER(ctypes.c_int))
_open_file = _declare("apf_open_file", ctypes.c_int, _Comm, ctypes.c_char_p, _char_pp, ctypes.c_int,
                      ctypes.POINTER(_OpenOptions), ctypes.POINTER(_run_p))
_open_text = _declare("apf_open_text", ctypes.c_int, _Comm, ctypes.c_char_p, ctypes.c_char_p, _char_pp,
                      ctypes.c_int, ctypes.POINTER(_OpenOptions), ctypes.POINTER(_run_p))
_open_checkpoint = _declare("apf_open_checkpoint", ctypes.c_int, _Comm, ctypes.c_char_p, ctypes.c_char_p, _char_pp,
                            ctypes.c_int, ctypes.POINTER(_OpenOptions), ctypes.POINTER(_run_p))
_open_error_text = _declare("apf_open_error_text", ctypes.c_char_p)
_step = _declare("apf_step", ctypes.c_int, _run_p, ctypes.c_long)
_step_to_time = _declare("apf_step_to_time", ctypes.c_int, _run_p, ctypes.c_double)
_current_step = _declare("apf_current_step", ctypes.c_long, _run_p)
_current_time = _declare("apf_current_time", ctypes.c_double, _run_p)
_last_step = _declare("apf_last_step", ctypes.c_long, _run_p)
_robot_count = _declare("apf_robot_count", ctypes.c_int64, _run_p)
_owned_count = _declare("apf_owned_count", ctypes.c_int, _run_p)
_dimension = _declare("apf_dimension", ctypes.c_int, _run_p)
_owned_indices = _declare("apf_owned_indices", ctypes.c_int, _run_p, ctypes.POINTER(ctypes.c_int64), ctypes.c_int)
_owned_states = _declare("apf_owned_states", ctypes.POINTER(ctypes.c_double), _run_p)
_set_inputs = _declare("apf_set_inputs", ctypes.c_int, _run_p, ctypes.POINTER(ctypes.c_double), ctypes.c_int)
_get_metrics = _declare("apf_get_metrics", ctypes.c_int, _run_p, ctypes.POINTER(_Metrics))
_outcome = _declare("apf_outcome", ctypes.c_char_p, _run_p)
_end_reason = _declare("apf_end_reason", ctypes.c_char_p, _run_p)
_StepCallback = ctypes.CFUNCTYPE(ctypes.c_int, _run_p, ctypes.c_long, ctypes.c_void_p)
_set_step_callback = _declare("apf_set_step_callback", ctypes.c_int, _run_p, _StepCallback, ctypes.c_void_p)
_write_checkpoint = _declare("apf_write_checkpoint", ctypes.c_int, _run_p)
_finish = _declare("apf_finish", ctypes.c_int, _run_p)
_destroy = _declare("apf_destroy", None, _run_p)
_error_text = _declare("apf_error_text", ctypes.c_char_p, _run_p)


def version():
    """the library's version, "MAJOR.MINOR.PATCH" (apf_version)"""
    return _version(None, None, None).decode()


def _text(value):
    return value.decode(errors="replace") if value else ""


class Run:
    """A run of apfsim on the communicator comm (every rank of comm makes the same calls in
    the same order: the constructor, step, step_to_time, metrics, write_checkpoint, finish
    and close are collective; the others are local).

    config: the path of a configuration file (str or os.PathLike), or the configuration's
    text (libconfig syntax) when text=True or when the string holds a newline; a text's
    messages name it source_name (default "<text>"), and its relative robots file is taken
    from the current directory. overrides: strings in --set syntax ("simulation.steps=32000").
    output_dir, overwrite, quiet: as -o, --overwrite and -q of the executable.
    restart: the path of a checkpoint (DIR/checkpoint.bin, from write_checkpoint or
    simulation.checkpoint_every) to continue, as `apfsim --restart CHECKPOINT [CONFIG]`
    (apf_open_checkpoint): config None takes the checkpoint's own configuration, and the run
    goes on into the checkpoint's directory; on any number of ranks.
    controller: a Python function of an apfsim.ControllerState returning the owned robots'
    control u, shape (n_owned, 2), in place of the configuration's law (control.law =
    "plugin" through the C plugin ABI; apfsim.controller's text); None: the configuration's.
    no_files: the run writes no file and makes no directory (apf_open_options.no_files): its
    figures (metrics) are all it gives.
    A failure raises apfsim.Error (code ERR_CONFIG for a bad configuration, its text the
    messages with file, line and key) on every rank."""

    def __init__(self, config=None, overrides=(), comm=None, output_dir=None, overwrite=False, quiet=False,
                 text=None, source_name=None, restart=None, controller=None, no_files=False):
        self._handle = None
        self._finished = None
        # the callbacks live as long as the run (the library calls them until apf_destroy)
        self._controller = _controller.make_table(controller) if controller is not None else None
        comm = MPI.COMM_WORLD if comm is None else comm
        if isinstance(overrides, (str, bytes)):
            overrides = [overrides]
        encoded = [o.encode() if isinstance(o, str) else bytes(o) for o in overrides]
        array = (ctypes.c_char_p * max(len(encoded), 1))(*encoded)
        options = _OpenOptions(os.fsencode(output_dir) if output_dir is not None else None,
                               1 if overwrite else 0, 1 if quiet else 0,
                               ctypes.pointer(self._controller[0]) if self._controller else None,
                               1 if no_files else 0)
        if text is None:
            text = isinstance(config, str) and "\n" in config
        handle = _run_p()
        c_comm = _Comm(MPI._handleof(comm))
        if restart is not None:
            if text:
                raise ValueError("apfsim.Run: restart takes a configuration file's path (or None), not text")
            call = "apf_open_checkpoint"
            status = _open_checkpoint(c_comm, os.fsencode(restart), os.fsencode(config) if config is not None else None,
                                      array, len(encoded), ctypes.byref(options), ctypes.byref(handle))
        elif text:
            call = "apf_open_text"
            name = source_name.encode() if source_name else None
            status = _open_text(c_comm, config.encode(), name, array, len(encoded), ctypes.byref(options),
                                ctypes.byref(handle))
        else:
            call = "apf_open_file"
            status = _open_file(c_comm, os.fsencode(config), array, len(encoded), ctypes.byref(options),
                                ctypes.byref(handle))
        if status != SUCCESS:
            raise Error(status, _text(_open_error_text()), call)
        self._handle = handle
        self.comm = comm

    # --- the handle's life -------------------------------------------------------------
    def _live(self):
        if self._handle is None:
            raise Error(ERR_STATE, "apfsim: error: the run is closed\n", "Run")
        return self._handle

    def _check(self, status, call):
        if status != SUCCESS:
            raise Error(status, _text(_error_text(self._handle)), call)

    def close(self):
        """Frees the run (finishing it first if finish was not called: its files closed,
        summary.json written). Collective; a second call does nothing."""
        if self._handle is not None:
            handle, self._handle = self._handle, None
            _destroy(handle)

    @property
    def closed(self):
        return self._handle is None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # --- stepping ----------------------------------------------------------------------
    def step(self, n=1, callback=None):
        """Advances n steps (never past the last step), making every output row, check and
        checkpoint on the way; raises Error (ERR_RUN, ERR_STOPPED) if the run ended early.
        callback: a function of the step called after every step (apf_set_step_callback),
        on every rank, which may read the run (states, metrics) but not step it; a true
        return (the same on every rank) ends step there. Collective."""
        handle = self._live()
        if callback is None:
            self._check(_step(handle, int(n)), "apf_step")
            return
        raised = []

        def after_step(_run, step, _user):
            try:
                return 1 if callback(step) else 0
            except BaseException as error:  # an exception cannot cross C: it ends the stepping
                raised.append(error)
                return 1

        function = _StepCallback(after_step)
        self._check(_set_step_callback(handle, function, None), "apf_set_step_callback")
        try:
            status = _step(handle, int(n))
        finally:
            _set_step_callback(handle, _StepCallback(), None)
        if raised:
            raise raised[0]
        self._check(status, "apf_step")

    def step_to_time(self, t):
        """Advances to the last step whose time is at most t. Collective."""
        self._check(_step_to_time(self._live(), float(t)), "apf_step_to_time")

    @property
    def step_index(self):
        """the step the states are at (0 at t_start)"""
        return _current_step(self._live())

    @property
    def time(self):
        return _current_time(self._live())

    @property
    def last_step(self):
        return _last_step(self._live())

    @property
    def robot_count(self):
        return _robot_count(self._live())

    @property
    def owned_count(self):
        return _owned_count(self._live())

    # --- the owned robots --------------------------------------------------------------
    @property
    def states(self):
        """The owned robots' states as the run holds them, no copy: a read-only float64
        array of owned_count x 2 dimension (x, y, vx, vy; in 3-D x, y, z, vx, vy, vz), rows
        in increasing global index. It views
        the library's memory and is valid only until the next collective call on the run
        (step, step_to_time, metrics, write_checkpoint, finish, close): after one, read the
        property again; keep values with .copy()."""
        handle = self._live()
        n = _owned_count(handle)
        width = 2 * _dimension(handle)
        pointer = _owned_states(handle)
        if n == 0 or not pointer:
            return np.empty((0, width))
        array = np.ctypeslib.as_array(pointer, shape=(n, width))
        array.flags.writeable = False
        return array

    @property
    def dimension(self):
        """the run's space, 2 or 3 (simulation.dimension): the columns of positions"""
        return _dimension(self._live())

    @property
    def positions(self):
        """owned_count x dimension (x, y, and z in 3-D): a strided read-only view of states
        (same lifetime)"""
        d = self.dimension
        return self.states[:, 0:d]

    @property
    def velocities(self):
        """owned_count x dimension (vx, vy, and vz in 3-D): a strided read-only view of
        states (same lifetime)"""
        d = self.dimension
        return self.states[:, d:2 * d]

    @property
    def global_indices(self):
        """the owned robots' 0-based global indices, increasing (an int64 array, a copy)"""
        handle = self._live()
        n = _owned_count(handle)
        indices = np.empty(n, dtype=np.int64)
        if n:
            self._check(_owned_indices(handle, indices.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)), n),
                        "apf_owned_indices")
        return indices

    def set_inputs(self, inputs):
        """Robot-level inputs (apf_set_inputs): an external force on each owned robot,
        shape (owned_count, dimension) in global index order, added to its control u from now on
        (held over every step and stage until set again; the actuator limit and the safety
        filter still bind); None: none again. Copied. Local: each rank its own robots
        (from a step callback too)."""
        handle = self._live()
        if inputs is None:
            self._check(_set_inputs(handle, None, 0), "apf_set_inputs")
            return
        n, d = _owned_count(handle), _dimension(handle)
        array = np.ascontiguousarray(inputs, dtype=np.float64)
        if array.shape != (n, d):
            raise ValueError(f"apfsim.Run.set_inputs: expected shape ({n}, {d}), got {array.shape}")
        self._check(_set_inputs(handle, array.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), n), "apf_set_inputs")

    # --- figures, files, the end -------------------------------------------------------
    @property
    def metrics(self):
        """The run's figures so far, the same on every rank (apf_metrics as a dict:
        step, steps_done, time, centroid ((x, y), or (x, y, z) in 3-D), centroid_distance, max_formation_error,
        min_obstacle_clearance, min_workspace_clearance, min_robot_separation,
        robot_contacts, saturated_stages, time_done (the time of steps_done), and the safety
        filter's ledger safety_on, safety_filtered_stages, safety_saturated_stages,
        safety_infeasible_stages, safety_min_h (NaN without the filter); one with nothing
        to measure is +-inf). Collective: every rank reads it."""
        m = _Metrics()
        handle = self._live()
        self._check(_get_metrics(handle, ctypes.byref(m)), "apf_get_metrics")
        centroid = (m.centroid[0], m.centroid[1]) + ((m.centroid_z,) if _dimension(handle) == 3 else ())
        return {"step": m.step, "steps_done": m.steps_done, "time": m.time,
                "centroid": centroid, "centroid_distance": m.centroid_distance,
                "max_formation_error": m.max_formation_error, "min_obstacle_clearance": m.min_obstacle_clearance,
                "min_workspace_clearance": m.min_workspace_clearance,
                "min_robot_separation": m.min_robot_separation, "robot_contacts": m.robot_contacts,
                "saturated_stages": m.saturated_stages, "time_done": m.time_done,
                "safety_on": bool(m.safety_on), "safety_filtered_stages": m.safety_filtered_stages,
                "safety_saturated_stages": m.safety_saturated_stages,
                "safety_infeasible_stages": m.safety_infeasible_stages, "safety_min_h": m.safety_min_h}

    @property
    def outcome(self):
        """"running", "ended" (it ended early: finish settles how), and after finish the
        end's kind as summary.json's "failure" names it ("completed", "collision",
        "robot_collision", ...): apf_outcome. Local."""
        return _outcome(self._live()).decode()

    @property
    def end_reason(self):
        """after finish, summary.json's "reason" ("completed", the failure's message);
        "" before (apf_end_reason). Local."""
        return _end_reason(self._live()).decode()

    def write_checkpoint(self):
        """DIR/checkpoint.bin of the current step (apfsim --restart continues it). Collective."""
        self._check(_write_checkpoint(self._live()), "apf_write_checkpoint")

    def finish(self):
        """Ends the run where it is: files closed, summary.json written. Raises Error with
        the run's end (ERR_RUN, ERR_STOPPED) if it failed; a second call raises the same.
        The handle stays until close. Collective."""
        self._check(_finish(self._live()), "apf_finish")
