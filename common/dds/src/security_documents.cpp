#include "coteach/dds/security_documents.hpp"

#include <sstream>
#include <stdexcept>

namespace coteach::dds {
namespace {

const char* kHeader = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";

void domains(std::ostringstream& out, const char* indent) {
  out << indent << "<domains><id_range><min>0</min><max>232</max></id_range></domains>\n";
}

void topic_rule(std::ostringstream& out, const std::string& expression, bool encrypt) {
  const char* kind = encrypt ? "ENCRYPT" : "NONE";
  out << "        <topic_rule>\n"
      << "          <topic_expression>" << expression << "</topic_expression>\n"
      << "          <enable_discovery_protection>" << (encrypt ? "true" : "false")
      << "</enable_discovery_protection>\n"
      << "          <enable_liveliness_protection>false</enable_liveliness_protection>\n"
      << "          <enable_read_access_control>true</enable_read_access_control>\n"
      << "          <enable_write_access_control>true</enable_write_access_control>\n"
      << "          <metadata_protection_kind>" << kind << "</metadata_protection_kind>\n"
      << "          <data_protection_kind>" << kind << "</data_protection_kind>\n"
      << "        </topic_rule>\n";
}

void topic_list(std::ostringstream& out, const char* element, std::optional<Role> role,
                bool publish) {
  std::ostringstream topics;  // this role's topics, one per line
  if (role) {
    for (const TopicSpec& t : topic_table()) {
      if (publish ? role_publishes(*role, t) : role_subscribes(*role, t)) {
        topics << "            <topic>" << t.name << "</topic>\n";
      }
    }
  }
  if (topics.str().empty()) return;
  out << "        <" << element << ">\n          <topics>\n"
      << topics.str() << "          </topics>\n        </" << element << ">\n";
}

}  // namespace

std::string governance_xml() {
  std::ostringstream out;
  out << kHeader << "<!-- coteach site governance, written from the topic table -->\n"
      << "<dds>\n  <domain_access_rules>\n    <domain_rule>\n";
  domains(out, "      ");
  out << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
      << "      <enable_join_access_control>true</enable_join_access_control>\n"
      << "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
      << "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
      << "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
      << "      <topic_access_rules>\n";
  for (const TopicSpec& t : topic_table()) {
    topic_rule(out, t.name, t.protection == Protection::kEncrypt);
  }
  topic_rule(out, "*", false);  // any other name: access-controlled, so default DENY refuses it
  out << "      </topic_access_rules>\n    </domain_rule>\n  </domain_access_rules>\n</dds>\n";
  return out.str();
}

std::string subject_name(const std::string& common_name, const std::string& organization) {
  for (const std::string* part : {&common_name, &organization}) {
    if (part->empty()) throw std::invalid_argument("a subject name part is empty");
    if (part->find_first_of(",+\"\\<>;=/") != std::string::npos || part->front() == ' ' ||
        part->back() == ' ' || part->front() == '#') {
      throw std::invalid_argument("'" + *part +
                                  "' contains a character a certificate subject would escape "
                                  "(, + \" \\ < > ; = / or a leading #, leading/trailing space)");
    }
  }
  return "CN=" + common_name + ",O=" + organization;
}

std::string permissions_xml(const std::string& grant_name, const std::string& subject,
                            std::optional<Role> role, const std::string& not_before,
                            const std::string& not_after) {
  std::ostringstream out;
  out << kHeader << "<!-- coteach permissions of " << grant_name << " (role "
      << (role ? role_name(*role) : "none: no topics") << "), written from the topic table -->\n"
      << "<dds>\n  <permissions>\n    <grant name=\"" << grant_name << "\">\n"
      << "      <subject_name>" << subject << "</subject_name>\n"
      << "      <validity>\n        <not_before>" << not_before << "</not_before>\n"
      << "        <not_after>" << not_after << "</not_after>\n      </validity>\n";
  // The allow rule names the domains even without topics: joining a domain needs it.
  out << "      <allow_rule>\n";
  domains(out, "        ");
  topic_list(out, "publish", role, true);
  topic_list(out, "subscribe", role, false);
  out << "      </allow_rule>\n";
  out << "      <default>DENY</default>\n    </grant>\n  </permissions>\n</dds>\n";
  return out.str();
}

}  // namespace coteach::dds
