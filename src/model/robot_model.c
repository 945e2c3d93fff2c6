/* The robot models' kinematics (see robot_model.h). */
#include "model/robot_model.h"

void robot_model_unicycle_inputs(double theta, const double w[2], double l, double max_speed, double max_turn_rate,
                                 double *v, double *omega)
{
    const double c = cos(theta), s = sin(theta);
    double speed = c * w[0] + s * w[1], turn = (-s * w[0] + c * w[1]) / l;
    /* each input clipped to its own limit (INFINITY: none), as a robot's wheels saturate */
    *v = fmax(-max_speed, fmin(max_speed, speed));
    *omega = fmax(-max_turn_rate, fmin(max_turn_rate, turn));
}
