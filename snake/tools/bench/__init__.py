"""Benchmark of the simulator against bare MuJoCo, and how its cost grows.

``python -m snake bench [--quick | --full] [--out renders/bench.json]`` prints a table and writes the JSON
atomically. Every row is the median of ``repeats`` runs with its spread (min, max); the rows of one section
are measured in interleaved rounds in one process, so ratios hold on a shared, noisy machine. The load average
(``os.getloadavg()``) is recorded before and after. Times are wall-clock (``time.perf_counter``) except the
bare ``mj_step`` grid, which reuses :func:`snake.tools.measure.step_rate` (process CPU time, wall for
reference).

Sections (``rows[i]["section"]``):

* ``bare``: ``mj_step`` of the straight snake rolling sideways for n = 6, 9, 15, 30 units and N = 8, 12, 16
  rollers: steps/s and real-time factor.
* ``closed_loop``: ``snake.run.simulate`` with the MuJoCo backend (state read, controller, decoupling, actuator
  write, logging) for fig9 and fig12, against bare stepping of the same model for the same physics steps: the
  bare run replays the closed loop's own ctrl sequence from its own post-settle state (``mj_setState``), so it
  follows the same trajectory (same contacts, same solver work); ``replay_exact`` says the final qpos matched.
  The settle phase (``MujocoSettings.settle_time``) is in both.
* ``cli``: the same closed loop end to end through ``python -m snake run fig9 --backend mujoco`` (new processes):
  the wall time of the extra simulated seconds of a long run over a short one, against bare ``mj_step`` of
  ``models/scene7.xml`` at rest over the same simulated time and against the replayed fig9 physics.
* ``env``: the dm_control environment (snake.env, fig9 track, baseline policy) against the bare closed loop
  (``snake.run.simulate``) over the same simulated time: environment steps/s and the wall and CPU-time
  ratios (process CPU time is the steadier one on a shared machine).
* ``ideal``: the ideal backend (RK4, control step 0.01 s) running the composite law of Fig. 9 (configuration
  rows 1, 3, 5, eps 0.05; the one law of the paper valid for every n >= 6 with the same options) for
  n = 6 ... 50 with phi0 = paper_initial_angles(n): wall s per simulated s, and the fitted exponent p of
  cost ~ n^p.
* ``ideal_batch``: :func:`snake.run.ideal_rollout.batched_ideal_rollouts` of fig9 variants (initial shapes
  scaled) on 1 and 2 threads (numba ``prange``), interleaved: throughput in simulated s per wall s.
* ``jit``: cold and warm start of the compiled path, each in a new process: the first fig9 run (import
  excluded) with an empty JIT cache (compilation included) and again with the cache the first one wrote; wall
  time (the keys) and the process's CPU time (what a quiet machine would take, roughly, on a shared one).
* ``controller``: one call of each control law (fig7-fig12 options; grouped: every 2nd/3rd unit) and
  ``constraint_matrices`` (eq. 6, A and B) and its derivatives, per call, for n = 6 ... 50.
* ``render``: :func:`snake.render.video.render_trajectory` of a MuJoCo fig9 log at 640x480 and 1280x720 (default
  VideoOptions): total fps, and ms/frame of rendering and of encoding (blocked time, and the encoder's CPU).
* ``render_parallel``: the main job's two fig9 videos rendered at once, in segments on one process per core
  (:func:`snake.render.scenario_video.render_run_videos`, default VideoOptions, 640x480): frames/s in total,
  steady (each video's own rate, summed) and with the processes' start-up.
* ``main_job`` (``--main-job`` only): :func:`~snake.tools.bench.main_job.bench_main_job`, the README's main job
  timed whole in a new process (wall, CPU, each video's frames and size, the videos' rate in total) and, with
  ``--fresh-clone``, the README's main-job line verbatim in a fresh clone.
* ``rollout``: a batch of independent rollouts on 1 and 2 workers. Our closed loop is Python (the controller
  reads the state every control step), which ``mujoco.rollout`` (open-loop controls) cannot run, so the sweep
  runs as a process pool of closed-loop runs; a bare ``mujoco.rollout`` row (open loop, zero ctrl) is the
  reference for what the threads scale to.
* ``sweep`` (``--sweep-scaling`` only): :func:`~snake.tools.bench.sweep_scaling.bench_sweep_scaling`, the same
  ``python -m snake sweep`` on a local Ray instance of 1 and 2 workers, the Ray start apart.
* ``memory``: peak RSS (``ru_maxrss``) of a child process running a closed-loop fig9 run with logging, and of
  one rendering its log to MP4 (plus the ffmpeg child's peak).

The package: :mod:`~snake.tools.bench.harness` (the command, the timing of each section, the targets, the JSON and
the table), :mod:`~snake.tools.bench.budget` (what each mode measures), :mod:`~snake.tools.bench.rows` (rows
and table), :mod:`~snake.tools.bench.cases` (the scenarios scaled to n units), and one module per section:
``bare``, ``closed_loop``, ``end_to_end`` (section ``cli``), ``env``, ``ideal``, ``ideal_batch``, ``jit``,
``control_laws`` (section ``controller``), ``render``, ``render_parallel``, ``rollout``, ``memory``, ``sweep_scaling`` (section
``sweep``).
"""
