#include "coteach/wire/serving.hpp"

#include "coteach/io/policy_yaml.hpp"
#include "coteach/wire/training.hpp"

namespace coteach::wire {

msg::PolicyModel policy_message(const std::string& robot_name, std::uint64_t version,
                                const std::string& text, const std::string& producer,
                                double stamp) {
  msg::PolicyModel m;
  m.robot_name(robot_name);
  m.version(version);
  m.content_hash(io::policy_text_hash(text));
  m.stamp(stamp);
  m.producer(producer);
  m.text(text);
  return m;
}

msg::TaskConfig task_message(const std::string& robot_id, std::uint64_t revision,
                             const std::vector<TaskObject>& objects, double stamp) {
  msg::TaskConfig t;
  t.robot_id(robot_id);
  t.stamp(stamp);
  t.revision(revision);
  t.objects(objects_message(objects));
  return t;
}

}  // namespace coteach::wire
