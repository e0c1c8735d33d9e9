#pragma once
// Scripted experts that produce demonstrations with ground truth: a truck-loading excavator
// operator and a generic joint-space expert for any robot.
//
// Motion model (both experts). A demonstration is a sequence of phases; each phase moves a fixed
// subset of joints to targets while the others hold. Every joint move follows a smooth velocity
// profile (raised-cosine ramps of cruise / 4 rad/s^2, kept within 0.1-0.15 s, then cruise; short
// moves peak lower) at a cruise speed of U(0.45, 0.8) x max_velocity x the demo's speed factor
// U(0.85, 1.15); velocity and acceleration are continuous. Within a phase joints start after
// random delays U(0, 0.25) s; phase scripts may instead align a joint with the end of the
// phase's leading move or start it just after the lead (see the truck-loading phases). The next
// phase starts up to 0.15 s before the previous one has finished or, with probability 0.3,
// after a hesitation pause U(0, 0.3) s; delays and pauses scale with 1 / speed factor. A joint
// never starts a move before its previous one has finished. Demos begin and end with 0.5 s at
// rest and are sampled at the robot's sample rate. Recorded positions and velocities carry white
// Gaussian sensor noise; the recorded pose is forward kinematics of the noisy positions.
//
// Determinism: all randomness comes from coteach::sim::Rng streams seeded by (seed, demo index),
// so demo i is identical whatever the number of demos, on every platform.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/dpmirl.hpp"
#include "coteach/core/primitive.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/sim/plant.hpp"

namespace coteach::sim {

/// Ground-truth labels: joint j is moving when |true velocity| > kMotionThresholdFraction x
/// joints[j].max_velocity [rad/s] (class 1 above +threshold, 3 below -threshold, else 2).
inline constexpr double kMotionThresholdFraction = 0.05;

/// Ground-truth primitive of one true velocity vector (robot.dof() entries) [rad/s].
PrimitiveCode true_primitive(const RobotModel& robot, const double* velocity);

struct SimOptions {
  std::size_t demos = 6;
  std::uint64_t seed = 1;
  std::size_t cycles = 5;         ///< task cycles per demo, >= 1
  double position_noise = 0.002;  ///< [rad] std. dev. of the noise on recorded positions
  double velocity_noise = 0.02;   ///< [rad/s] std. dev. of the noise on recorded velocities
};

/// Options of the generic expert; `cycles` counts passes through its four waypoints.
using GenericOptions = SimOptions;

/// One occurrence of a phase in a demonstration.
struct PhaseStart {
  int phase = 0;           ///< index into SimulatedDataset::phase_names
  std::size_t cycle = 0;   ///< task cycle, from 0
  std::size_t sample = 0;  ///< first sample labelled with this phase
  std::size_t object = 0;  ///< the phase's task object, index into Demonstration::objects
  /// Planned (noise-free, jittered) pose where the phase starts, i.e. where the previous phase's
  /// targets put the tool, in the object's frame (see to_object_frame).
  ObjectState start_waypoint = ObjectState::Zero();
  /// Planned pose once this phase's joints have reached their targets, in the object's frame.
  ObjectState end_waypoint = ObjectState::Zero();
};

struct SimulatedDemo {
  /// What a recorder would have stored: noisy positions and velocities, pose = FK of the noisy
  /// positions, task objects (truck loading: pile, truck; generic: a, b).
  Demonstration demo;
  Eigen::MatrixXd true_position;  ///< T x n [rad], noise-free
  Eigen::MatrixXd true_velocity;  ///< T x n [rad/s], noise-free (analytic, not differenced)
  Eigen::MatrixXd true_pose;      ///< T x 4, FK of true_position
  std::vector<PrimitiveCode> true_primitive;  ///< T, from true_velocity (see true_primitive)
  /// T: phase under way at each sample, index into phase_names. A pause before a phase belongs
  /// to that phase; when phases overlap, samples belong to the later one once it has started.
  std::vector<int> phase;
  std::vector<PhaseStart> phase_starts;  ///< in time order; phase_starts[0].sample == 0
  double speed_factor = 1.0;             ///< this demo's human timing factor
};

/// Fills demo.phase (one label per sample) from demo.phase_starts: each phase from its first
/// sample up to the next phase's. phase_starts must be in sample order and demo.phase sized.
void label_phases(SimulatedDemo& demo);

struct SimulatedDataset {
  RobotModel robot;                        ///< the robot that was simulated
  std::vector<std::string> phase_names;    ///< in cycle order
  std::vector<std::size_t> phase_objects;  ///< per phase, index into object_names
  std::vector<std::string> object_names;   ///< order of every demo's objects
  std::vector<SimulatedDemo> demos;
};

/// Truck loading with an excavator. Per demo the pile is placed at bearing U(-25, 25) deg,
/// horizontal distance U(0.42, 0.56) m, z = 0 and the truck at bearing U(60, 115) deg (left),
/// distance U(0.38, 0.52) m, bed height z = 0.12 m. Each cycle runs the phases of
/// truck_loading_phases() from a rest pose above the pile; joint targets come from IK at
/// waypoints in the object frames (x, y, z [m], pitch [rad]), jittered per cycle (0.01 m per
/// axis, 0.04 rad pitch):
///  - dig entry pile + (0.10, 0, 0.04), pitch -1.1: reached exactly by lower_pile (boom) and
///    reach (arm), the bucket having been set by the previous dump;
///  - fill pile + (-0.06, 0, 0.02): dig moves arm and bucket only, so the fill pitch follows
///    from the geometry (about -1.9 to -2.7);
///  - above the truck, truck + (0, 0, 0.12), and dump height, truck + (0, 0, 0.05): the boom
///    sets the height; with arm and bucket held from the fill, the radial distance is off by up
///    to 0.06 m (the bucket stays over the bed);
///  - relative boom moves: lift +0.25 rad, raise +0.15 rad, 0.25 rad above the dig entry while
///    swinging back (0.03 rad jitter); dump opens the bucket to the next dig-entry angle and
///    moves the arm 35-50 % of the way back out.
/// Placements whose un-jittered cycle cannot be scripted (a waypoint out of reach, a move too
/// small to show its primitive) are redrawn, and so is a cycle's jitter when it makes a motion
/// infeasible; since the carry radius is set by the dig, accepted truck distances correlate
/// with pile distances. For other excavator-like robots all lengths scale with the reach.
/// Demonstration::name = "demo_000", ...; objects pile, truck.
/// Throws std::invalid_argument if the robot is not excavator-like (see excavator_geometry) or
/// the options are invalid, std::runtime_error if no feasible placement is found.
SimulatedDataset simulate_truck_loading(const RobotModel& robot, const SimOptions& options);

/// A fresh random truck-loading configuration for this robot: the placement and start pose of a
/// one-cycle simulate_truck_loading demo with this seed (the experts' distribution and
/// feasibility checks). Throws as simulate_truck_loading.
TruckTask draw_truck_task(const RobotModel& robot, std::uint64_t seed);

/// The truck-loading phases in cycle order, with the primitives (joint order swing, boom, arm,
/// bucket) they produce: lower_pile 2322, reach 2212, dig 2232/2233/2223, lift 2122,
/// swing_to_truck 1122 then 1222, lower_truck 2322, dump 2211/2221, raise 2122, swing_to_pile
/// 3222 then 3322. The first five belong to the pile, the others to the truck.
const std::vector<std::string>& truck_loading_phases();

/// A joint-space expert for any robot with at least 2 joints: per seed, two disjoint sets A and B
/// of 1-2 joints and four waypoints W0..W3 within the limits; each cycle moves A (W0 -> W1), B
/// (-> W2), A back (-> W3), B back (-> W0), with per-demo and per-cycle jitter. Objects "a" and
/// "b" sit 0.02 m below the tool point at W0 and W2 (per demo). Phases leave_a, to_b, leave_b,
/// to_a; each belongs to the object nearer to where it starts.
/// Throws std::invalid_argument for robots with fewer than 2 joints or invalid limits/options.
SimulatedDataset simulate_generic(const RobotModel& robot, const GenericOptions& options);

/// Where each phase starts, on average: per phase (in phase order), the true pose at the
/// phase's start samples in the frame of the phase's object, over all cycles of all demos.
struct GroundTruthSubgoal {
  std::string object;                        ///< object name
  std::string phase;                         ///< phase name
  std::size_t object_index = 0;              ///< into SimulatedDataset::object_names
  int phase_index = 0;                       ///< into SimulatedDataset::phase_names
  ObjectState mean = ObjectState::Zero();    ///< x, y, z [m], pitch [rad]
  ObjectState stddev = ObjectState::Zero();  ///< population standard deviation per component
  std::size_t count = 0;                     ///< phase occurrences averaged
};

std::vector<GroundTruthSubgoal> ground_truth_subgoals(const SimulatedDataset& dataset);

}  // namespace coteach::sim
