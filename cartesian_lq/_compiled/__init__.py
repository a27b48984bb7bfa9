"""The compiled (numba) code: the servo kernel and the dense loops the plant shares.

* :mod:`~cartesian_lq._compiled.dense`: ``compiled`` (numba's ``njit`` as every kernel
  uses it: cached, IEEE arithmetic, no runtime), the dense loops and solves; the plant
  (:mod:`cartesian_lq._rk4`) imports only this module;
* :mod:`~cartesian_lq._compiled.layout`: the servo kernel's work array and output
  block, declared once, evaluated by the same function in the kernel and in the glue;
* :mod:`~cartesian_lq._compiled.orientation`: Euler angles, their rate maps and the
  chart policy of :mod:`cartesian_lq.charts`, compiled;
* :mod:`~cartesian_lq._compiled.friction`: the friction model of the sample;
* :mod:`~cartesian_lq._compiled.riccati`: one Riccati pass, the factor of S', the
  stationary costate;
* :mod:`~cartesian_lq._compiled.stages`: the stages of one step;
* :mod:`~cartesian_lq._compiled.servo`: :func:`~cartesian_lq._compiled.servo.servo_step`
  and its status bits.

Importing this package imports none of them.
"""
