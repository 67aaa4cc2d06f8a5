// The weight flow of one synapse column in closed form, for a push of fixed direction.
//
// A column whose place cell is silent (x_j = 0) has de_:j/dt = -e_:j/tau_e, so its eligibility
// keeps its direction and decays as exp(-t/tau_e); with e frozen (the published wall manoeuvre)
// it is constant. The column's weights then follow
//
//   dw/dt = f(t) P_w(v),   v = eta/sigma^2 R e_:j(t0),   f(t) = exp(-(t - t0)/tau_e) or 1,
//
// where P_w is the projection of the l2_clip norm: components held at 0 (w_i = 0 and v_i <= 0)
// do not move, and the free part is projected onto the tangent of the sphere |w| = const.
// With A = integral of f, the solution is a great circle from w towards the direction of the
// free part of v: the angle phi between w and that direction obeys tan(phi/2) =
// tan(phi0/2) exp(-|v_free| A / |w|). A free component that reaches 0 on the way is clipped (it
// stays at 0: its push keeps its sign) and the circle restarts from there - exactly the flow
// that CVODE integrates with a clip event per weight, without the integration error.
// l1_initial has no constraint: w += A v.
#pragma once

namespace revreplay::model {

// Advance one column of na weights (na = action.count <= kMaxAction) over A >= 0 of the l2_clip
// flow (see above). Returns the number of clips. A column that is all zero, or whose free push
// is zero or parallel to w, stays.
int flow_column_l2(int na, double* w, const double* v, double A);
// w += A v (na weights).
void flow_column_l1(int na, double* w, const double* v, double A);

}  // namespace revreplay::model
