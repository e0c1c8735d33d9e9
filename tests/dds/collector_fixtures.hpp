#pragma once
// A small simulated dataset as the segmenter and trainer receive it: its announcement and its
// demos as assembled from the stream.
#include "coteach/wire/demo_stream.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/msg/Dataset.h"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/scripted_expert.hpp"

namespace coteach::test {

struct CollectorDataset {
  RobotModel robot = sim::default_excavator();
  std::vector<Demonstration> demos;
  CollectorDataset() {
    sim::SimOptions o;
    o.demos = 2;
    o.cycles = 1;
    o.seed = 5;
    for (auto& d : sim::simulate_truck_loading(robot, o).demos) demos.push_back(d.demo);
    demos[0].name = "d0";
    demos[1].name = "d1";
  }
  msg::DatasetAnnouncement announcement(std::uint64_t revision, std::size_t count = 2) const {
    msg::DatasetAnnouncement a;
    a.dataset("data");
    a.revision(revision);
    a.robot_name(robot.name);
    a.robot_description(io::robot_to_yaml(robot));
    a.robot_hash(io::robot_hash(robot));
    std::vector<msg::DatasetDemo> list;
    for (std::size_t i = 0; i < count; ++i) {
      msg::DatasetDemo d;
      d.demo_id(demos[i].name);
      d.sample_count(demos[i].size());
      list.push_back(d);
    }
    a.demos(list);
    return a;
  }
  wire::AssembledDemo assembled(std::size_t i) const {
    wire::AssembledDemo a;
    a.dataset = "data";
    a.demo_id = demos[i].name;
    a.complete = true;
    a.demo = demos[i];
    return a;
  }
};

}  // namespace coteach::test
