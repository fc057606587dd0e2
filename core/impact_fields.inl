// The impact record's fields, declared once (docs/model.md §3). Each line is
//   MILLSIM_IMPACT_FIELD(C++ type, name, storage, unit, meaning)
// with storage one of real (double), int32, uint32, kind (the ImpactKind enum). The struct
// Impact, the HDF5 compound type of /impacts, the tests' bit-for-bit comparison and the
// README's table of /impacts are all generated from this list, in this order.
// (No include guard: included once per use, with MILLSIM_IMPACT_FIELD defined by the includer.)
MILLSIM_IMPACT_FIELD(double, t, real, "s", "start time (first touch)")
MILLSIM_IMPACT_FIELD(double, dissipated_J, real, "J", "energy dissipated in the impact, normal + tangential")
MILLSIM_IMPACT_FIELD(double, dissipated_normal_J, real, "J", "normal part of the dissipation")
MILLSIM_IMPACT_FIELD(double, dissipated_tangential_J, real, "J", "tangential (friction) part of the dissipation")
MILLSIM_IMPACT_FIELD(double, impact_angle_deg, real, "deg", "angle of the centres' relative velocity to the normal at first touch (for a wall: the ball's centre against the wall's velocity at the contact point), in [0, 90]; below 30 is head-on")
MILLSIM_IMPACT_FIELD(double, v_n_m_s, real, "m/s", "normal approach speed of the centres at first touch, >= 0")
MILLSIM_IMPACT_FIELD(double, v_t_m_s, real, "m/s", "tangential relative speed of the centres at first touch")
MILLSIM_IMPACT_FIELD(double, v_slip_m_s, real, "m/s", "slip speed of the contact points at first touch (spin included): the tangential speed friction acts on")
MILLSIM_IMPACT_FIELD(double, duration_s, real, "s", "force-contact duration (0 for hard spheres)")
MILLSIM_IMPACT_FIELD(double, max_overlap_m, real, "m", "largest overlap during the impact (soft engine; 0 for hard spheres)")
MILLSIM_IMPACT_FIELD(double, wall_work_J, real, "J", "work of the wall on the ball during the impact (0 for ball-ball)")
MILLSIM_IMPACT_FIELD(double, contact_x_m, real, "m", "contact point at first touch, vial body frame (origin at the vial centre, z along its axis)")
MILLSIM_IMPACT_FIELD(double, contact_y_m, real, "m", "contact point, body y")
MILLSIM_IMPACT_FIELD(double, contact_z_m, real, "m", "contact point, body z (along the axis)")
MILLSIM_IMPACT_FIELD(std::int32_t, i, int32, "", "ball id")
MILLSIM_IMPACT_FIELD(std::int32_t, j, int32, "", "partner ball id (ball_ball) or wall id: 0 side, 1 cap -a, 2 cap +a")
MILLSIM_IMPACT_FIELD(std::uint32_t, flags, uint32, "", "bits: 1 open at the end of the run, 2 reload of an unseparated contact (soft), 4 made elastic by the TC model (event); real impacts are told by v_n_m_s, not by these")
MILLSIM_IMPACT_FIELD(ImpactKind, kind, kind, "", "enum: 0 ball_ball, 1 ball_side, 2 ball_cap")
