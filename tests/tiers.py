"""The test tiers, declared in one place: which tests carry which marker.

The markers and their meaning are registered in ``pyproject.toml``; ``conftest.py`` applies
this table when the tests are collected, and ``tests/test_tiers.py`` checks that every
entry names a test (and every case kept quick a case) that exists.

``python -m pytest`` runs every tier; ``python -m pytest -m "not slow"`` is the quick tier
for the edit-test loop. A test is slow when it takes more than about a second here, or
when it repeats over many cases what one case of it shows: a parametrized test then stays
quick in one case (:data:`SLOW_BUT_ONE`) so that the quick tier still runs its module.

Keys are ``"file::test function"`` (every case of a parametrized test) or a whole file
(``"file"``), paths relative to the repository root.
"""

from __future__ import annotations

FILES: dict[str, tuple[str, ...]] = {
    "tests/test_notebooks.py": ("notebooks", "slow"),
    "tests/test_franka_sim.py": ("franka", "slow"),
    "tests/test_franka_loop.py": ("franka",),
    "tests/test_franka_torque.py": ("franka",),
    "tests/test_ros_nodes.py": ("ros",),
    "tests/test_ros_messages.py": ("ros",),
    "tests/test_benchmarks.py": ("benchmarks",),
    # every test draws the paper's run; test_paper.py and test_cli.py write the figures
    "tests/test_figures.py": ("slow",),
}
"""Markers of every test in a file."""

TESTS: dict[str, tuple[str, ...]] = {
    # compile the numba kernels from a cold cache of their own
    "tests/test_cli.py::test_a_cold_cache_steps_numpy_compiles_aside_and_the_next_run_is_compiled": (  # noqa: E501
        "compile",
        "slow",
    ),
    "tests/test_cli.py::test_warmup_compiles_a_cold_cache_in_the_foreground_and_says_so": (
        "compile",
        "slow",
    ),
    # headless Chromium
    "tests/test_view.py::test_browser_screenshot_shows_the_robot": ("browser", "slow"),
    "tests/test_view.py::test_exported_animation_page_shows_its_first_pose_before_playing": (
        "browser",
        "slow",
    ),
    # long closed-loop runs
    "tests/test_controller.py::test_chart_switches_through_vertical_and_back": ("slow",),
    "tests/test_controller.py::test_warm_and_exact_torques_along_the_paper_trajectory": ("slow",),
    "tests/test_controller.py::test_costate_passes_lag_their_stationary_value": ("slow",),
    "tests/test_controller.py::test_paper_experiment_measurements": ("slow",),
    "tests/test_franka_loop.py::test_the_loop_on_the_plant_is_the_simulation": ("slow",),
    "tests/test_franka_loop.py::test_the_run_on_the_plant_reports_the_simulations_errors": (
        "slow",
    ),
    "tests/test_comparison.py::test_quick_comparison_runs_every_controller_on_every_scenario": (
        "slow",
    ),
    "tests/test_comparison.py::test_lq_accelerating_is_more_accurate_than_rr_pd_through_the_wrist_singularity": (  # noqa: E501
        "slow",
    ),
    "tests/test_robustness.py::test_exact_riccati_falls_back_at_the_wrist_singularity_and_recovers": (  # noqa: E501
        "slow",
    ),
    "tests/test_fast_path.py::test_chart_switches_on_a_pose_task": ("slow",),
    "tests/test_fast_path.py::test_accelerating_model_across_chart_switches": ("slow",),
    "tests/test_comparison.py::test_quick_comparison_tracks_with_the_moving_feedforward": ("slow",),
    "tests/test_comparison.py::test_format_table_has_one_row_per_run": ("slow",),
    "tests/test_track.py::test_ur5_from_its_path_gets_a_good_start": ("slow",),
    "tests/test_view.py::test_meshes_are_in_the_scene_frame": ("slow",),
    "tests/test_view.py::test_redundant_arms_mark_their_extra_frames": ("slow",),
    "tests/test_track.py::test_generated_spatial_three_link_arm": ("slow",),
    "tests/test_robustness.py::test_ur5_circle_error_stays_bounded_under_model_error": ("slow",),
    "tests/test_sweep_tools.py::test_a_sweep_with_failed_runs_does_not_report_success": ("slow",),
    "tests/test_limits.py::test_panda_driven_into_joint_4_stays_inside": ("slow",),
    "tests/test_cli.py::test_track_writes_figures_and_json": ("slow",),
    "tests/test_benchmarks.py::test_sweep_benchmark_measures_every_pool_size": ("slow",),
    "tests/test_benchmarks.py::test_step_benchmark_writes_every_variant_with_its_ratio": ("slow",),
    # collects six test files in a process of its own
    "tests/test_tiers.py::test_every_case_kept_quick_is_collected": ("slow",),
    "tests/test_cli.py::test_console_script_help": ("slow",),
    "tests/test_cli.py::test_paper_writes_figures_and_json": ("slow",),
    "tests/test_servo_contracts.py::test_a_numba_without_the_runtime_switch_warns_at_import": (
        "slow",
    ),
    "tests/test_view.py::test_the_core_does_not_import_meshcat": ("slow",),
    "tests/test_ros_nodes.py::test_in_real_time_the_messages_flow_and_a_silent_controller_times_out_to_zero": (  # noqa: E501
        "slow",
    ),
    "tests/test_ros_nodes.py::test_cartesian_lq_ros_runs_both_nodes_in_lock_step_and_passes_ros_args": (  # noqa: E501
        "slow",
    ),
    "tests/test_sweep_tools.py::test_the_sweep_command_runs_on_a_dask_scheduler": ("slow",),
    "tests/test_sweep.py::test_the_process_pool_and_dask_give_the_serial_table_bit_for_bit": (
        "slow",
    ),
    "tests/test_stiff_plant.py::test_damped_arm_agrees_with_radau": ("slow",),
    "tests/test_robustness.py::test_lq_near_singular_starts_give_finite_bounded_torques": ("slow",),
    "tests/test_robustness.py::test_start_far_from_the_reference_saturates_without_nan": ("slow",),
    "tests/test_robustness.py::test_reference_out_of_reach_keeps_torques_within_limits": ("slow",),
}
"""Markers of single tests (every case of a parametrized one)."""

SLOW_BUT_ONE: dict[str, str] = {
    "tests/test_controller.py::test_zero_correction_on_a_constant_reference_at_rest": (
        "ur5-moving"
    ),
    "tests/test_controller.py::test_set_point_cost_to_go_decreases_monotonically": "ur5",
    "tests/test_example_robot_data.py::test_default_circle_is_tracked_within_half_a_millimetre": (
        "ur3"
    ),
    "tests/test_example_robot_data.py::test_mujoco_plant_agrees_with_the_own_plant": "ur3",
    "tests/test_descriptions.py::test_class_tracks_the_default_circle_within_the_bound": (
        "prismatic_joint"
    ),
    "tests/test_descriptions.py::test_stiff_damping_tracks_as_the_undamped_arm": "15.0",
    "tests/test_fast_path.py::test_friction_faster_than_the_sample": "",
    "tests/test_fast_path.py::test_warm_variants": "",
    "tests/test_track.py::test_every_catalog_arm_tracks_the_default_circle": "",
    "tests/test_limits.py::test_qp_solution_equals_brute_force_enumeration": "",
    "tests/test_charts.py::test_convert_round_trip_and_omega": "",
    "tests/test_track.py::test_controller_options_are_forwarded": "",
    "tests/test_track.py::test_every_trajectory_is_tracked_on_ur3": "",
    "tests/test_servo_buffers.py::test_a_compiled_step_allocates_nothing": "",
    "tests/test_fast_path.py::test_preview_with_the_stationary_terminal_cost": "",
    "tests/test_comparison.py::test_lq_preview_with_a_stationary_terminal_cost_stays_bounded": "",
    "tests/test_baselines.py::test_tracks_a_pose_circle_on_ur5": "",
    "tests/test_limits.py::test_no_active_limit_is_todays_command": "",
    "tests/test_mujoco_plant.py::test_torque_driven_trajectory_agrees_with_pinocchio_plant": "",
    # property tests: one chart in the quick tier, both in the full suite
    "tests/test_charts.py::test_angles_round_trip_away_from_singularity": "",
    "tests/test_charts.py::test_angular_velocity_matrix_finite_differences": "",
    "tests/test_fast_path.py::test_every_catalog_arm_default_warm_step": "ur3",
    "tests/test_fast_path.py::test_costate_preview": "",
    "tests/test_fast_path.py::test_accelerating_model_across_a_restart": "",
    "tests/test_fast_path.py::test_range_barrier_moves_the_extra_reference_alike": "",
    "tests/test_view.py::test_every_catalog_arm_is_drawn_with_its_meshes": "ur3",
    "tests/test_mujoco_plant.py::test_tracking_in_mujoco_s_own_integrator_agrees_with_the_own_plant": (  # noqa: E501
        "ur5"
    ),
    "tests/test_accelerating.py::test_the_state_carries_the_last_two_samples": "",
}
"""Parametrized tests that are slow in every case but the one named (its id inside the
brackets; "" keeps the first case collected)."""


def markers_of(nodeid: str, first_case: bool) -> tuple[str, ...]:
    """The tier markers of one collected test.

    Args:
        nodeid: pytest's node id, ``"tests/test_x.py::test_y[case]"``.
        first_case: whether this is the first collected case of its test function.
    """
    path, _, name = nodeid.partition("::")
    function, _, rest = name.partition("[")
    case = rest[:-1] if rest else ""
    key = f"{path}::{function}"
    found = FILES.get(path, ()) + TESTS.get(key, ())
    if key in SLOW_BUT_ONE:
        kept = SLOW_BUT_ONE[key]
        if not (case == kept or (kept == "" and first_case)):
            found += ("slow",)
    return tuple(dict.fromkeys(found))
