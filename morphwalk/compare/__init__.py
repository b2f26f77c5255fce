"""Side by side: morphwalk's dynamics-morphing controller against placo's planned footsteps.

Both controllers walk the same point mass (the LIPM of :mod:`morphwalk.dynamics`) on the same soles,
with the same command schedules, given paths, pushes and fall test; only what decides the ZMP and
the feet differs. placo (Rhoban's planning and control library) is an optional extra:
``pip install "morphwalk[compare]"``.

- :mod:`.urdf`: the URDF of our humanoid (frames ``trunk``, ``left_foot``, ``right_foot``).
- :mod:`.adapter`: commands to per-step displacements ``(dx, dy, dθ)``; step timing matched to ours.
- :mod:`.placo_walker`: placo's walk pattern generator tracked with DCM feedback on the point mass.
- :mod:`.metrics`: the figures of merit, computed the same way from either log.
- :mod:`.runner`: both controllers on one scenario; the same push map for both.
- :mod:`.figures`: top views side by side, time series, footstep timing.
"""

from .adapter import StepCommand, StepTiming, matched_timing, pursuit_curvature, step_command
from .urdf import PLACO_FRAMES, humanoid_urdf

__all__ = ["PLACO_FRAMES", "StepCommand", "StepTiming", "humanoid_urdf", "matched_timing", "pursuit_curvature",
           "step_command"]
