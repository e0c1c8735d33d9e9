#pragma once
// The second simulated world: a compact excavator ("backhoe") with its own conventions, the
// drag-and-curl rules of DragJudge and an expert that operates the machine the way a skilled
// human does, through stick deflections on the closed-loop plant. Built independently of the
// reference world (excavator_sim.hpp, scripted_expert.hpp) so that what is learned can be
// checked on data it was not tuned on. Pure C++, deterministic, no I/O.
//
// Expert (simulate_backhoe). Each cycle is seven phases: approach (swing back to the pile, boom
// down, arm out, bucket opened to the dig attitude), penetrate (boom down into the pile), drag
// (arm in, the boom and bucket following), curl (bucket curled past DragParams::retain_curl,
// the arm still coming in), lift (boom up), swing_to_truck (swing, boom to the carry height, arm
// to the truck's reach) and dump (bucket opened past DragParams::release_pitch, arm out). The
// phase targets are joint positions from numeric IK (pose_ik) of waypoints in the pile's and the
// truck's radial frames, jittered per cycle. The expert moves a joint with a stroke: its stick
// deflection rises along a raised cosine (ramp time per demo), cruises, and is brought down
// along a braking curve from the remaining distance it sees (with the hydraulic lag allowed
// for), rate limited. The next phase starts while the previous one is still moving, once its
// moves are far enough along (how far: per demo and cycle), or, now and then, after all have
// stopped and a short pause. A stroke on a joint still moving in the same direction takes the
// moving stroke over; one in the other direction waits until the joint has stopped.
// Demos vary speed, ramps, braking, overlap and pausing; cycles vary waypoints, deflections and
// delays. A demo whose cycles do not all end in a dump without a spill is drawn again.
//
// Sensor model (differs from the scripted expert's white noise): each joint position reading is
// true + drift + white noise, quantised like an encoder; each velocity reading true + drift +
// white noise. Drifts are Ornstein-Uhlenbeck processes (time constant 4 s). With p =
// SimOptions::position_noise, v = SimOptions::velocity_noise: position drift sd p, white sd
// 0.5 p, quantum 0.75 p [rad]; velocity drift sd 0.5 v, white sd 0.75 v [rad/s]. The recorded
// pose is forward kinematics of the recorded positions.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "coteach/core/robot.hpp"
#include "coteach/sim/drag_judge.hpp"
#include "coteach/sim/plant.hpp"
#include "coteach/sim/scripted_expert.hpp"

namespace coteach::sim {

/// The compact excavator, built in code; the same robot as config/robots/backhoe.yaml (a unit
/// test keeps them in step). 30 Hz. Swing ring 0.03 m behind and 0.12 m above the base origin;
/// bent boom (0.30 m along, 0.05 m up) on a foot 0.012 m left of the centre line; arm 0.17 m;
/// bucket tip 0.08 m. Joints swing (+ = left), boom (+ = up), arm (+ = out) about -y as on the
/// reference robot, but bucket about +y: + = curl, - = dump; so pitch = boom + arm - bucket.
/// Control patterns "iso" and "sae" with the reference stick layout (right stick right = dump).
RobotModel backhoe();

/// The backhoe world's dig and dump rules (the DragParams defaults) and plant dynamics.
DragParams backhoe_drag_params();
PlantParams backhoe_plant_params();  ///< hydraulic_lag 0.1 s; the dig/dump fields are unused

/// The backhoe's plant: ExcavatorPlant with a DragJudge of backhoe_drag_params(). robot must
/// outlive it. Throws std::invalid_argument if the robot has no such pattern.
std::unique_ptr<ExcavatorPlant> make_backhoe_plant(const RobotModel& robot,
                                                   const std::string& pattern);

/// Phase names of a backhoe cycle (see the header comment); approach and dump belong to the
/// truck (where approach starts), the others to the pile.
const std::vector<std::string>& backhoe_phases();

/// A random backhoe task: pile at bearing U(-35, 5) deg (ahead, slightly right), horizontal
/// distance U(0.33, 0.41) m, z = 0; truck at bearing U(-120, -70) deg (right), distance
/// U(0.32, 0.42) m, bed z = 0.09 m; start: the tool 0.15 m above a point behind the pile centre,
/// bucket curled, swing up to 0.25 rad off the pile. The distribution of simulate_backhoe's
/// demos; deterministic in seed. Throws std::runtime_error if no feasible placement is found.
TruckTask draw_backhoe_task(std::uint64_t seed);

/// Backhoe truck-loading demonstrations (see the header comment); robot backhoe(), objects pile
/// and truck, Demonstration::name = "demo_000", .... Demo i depends only on (seed, i). Throws
/// std::invalid_argument for invalid options, std::runtime_error if a demo cannot be made.
SimulatedDataset simulate_backhoe(const SimOptions& options);

}  // namespace coteach::sim
