"""What every key of the ch. 4 bounds means, importable without numpy.

The command line's ``bounds predictive --help`` prints these lines.
"""

__all__ = ["PREDICTIVE_KEYS"]

#: Every key of :func:`predictive_bounds`, in its order, with what it is (``bounds predictive
#: --help`` prints these lines). The answer comes first; the thesis's own formulas are named so.
PREDICTIVE_KEYS: dict[str, str] = {
    "necessary_uav_speed_mps":
        "proven necessary: W*v_gv/f, W = the deadline set's width across the heading (below it "
        "no planner maps a GV that drives straight; the UAV maps at most f per metre flown)",
    "sufficient_uav_speed_mps":
        "the gap-free arc policy's speed ((4.8) + rotation with passes 1.158x faster): no cell "
        "left unseen in the project's simulations; not a proof",
    "necessary_uav_speed_any_footprint_motion_mps":
        "proven necessary without the f-per-metre premise: W*v_gv/(sqrt(2) f) (any path and "
        "footprint orientation; the footprint lies in a disc of radius f/sqrt(2))",
    "deadline_set_width_m": "W: width of the set of possible deadlines across the heading",
    "r_lower_m": "(4.4), corrected L = sqrt(d^2 + (w/2)^2): radius r_D of the deadline set",
    "r_upper_m": "(4.7): d_map + w/2, a disc holding every possible deadline",
    "r_exact_min_m": "numeric nearest forward extent of the deadline set (minus its tolerance)",
    "r_exact_max_m": "numeric farthest extent of the deadline set (plus its tolerance)",
    "thesis_4_5_necessary_uav_speed_mps":
        "(4.5) with r_lower_m, the thesis's 'necessary' speed: NOT proven (a half disc uncovers "
        "only 2 r_D v_gv of new area per second, not pi r_D v_gv)",
    "thesis_4_5_necessary_uav_speed_exact_mps": "(4.5) with r_exact_min_m: not proven either",
    "thesis_4_5_necessary_uav_speed_printed_mps": "(4.5) with the printed (4.4)",
    "thesis_4_8_sufficient_uav_speed_mps":
        "(4.8) + rotation with r_upper_m, the thesis's one pass per f: leaves gaps beside the "
        "heading in simulation",
    "thesis_4_8_sufficient_uav_speed_exact_mps": "(4.8) + rotation with r_exact_max_m",
    "thesis_4_8_sufficient_uav_speed_printed_mps": "(4.8) as printed (pi applied twice)",
    "necessary_speed_ratio": "necessary_uav_speed_mps / v_gv",
    "sufficient_speed_ratio": "sufficient_uav_speed_mps / v_gv",
    "revisit_factor": "1.158: worst drift between two visits of the back-and-forth arc, in f",
    "r_lower_printed_m": "(4.4) with the printed w^2/2",
    "r_lower_exact_angle_m": "(4.4) with the exact angle instead of the small-angle one",
    "r_lower_third_reading_m":
        "(4.4) reading A.2's l as L - pi*rho ((pi/2) rho subtracted twice), printed L",
    "r_tangent_shell_side_m": "farthest x-intercept of the tangent deadlines (A.5)-(A.8)",
    "r_farthest_closed_form_m": "closed-form farthest possible deadline",
    "arc_radius_m": "arc-policy radius R = r_upper_m + 3f/2",
    "arc_radius_exact_m": "R with r_exact_max_m",
    "boundary_tolerance_m": "accuracy of the numeric boundary (refinement estimate)",
    "boundary_spacing_m": "grid spacing of the numeric boundary",
}
