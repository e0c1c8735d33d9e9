#pragma once
// The DDS Security documents of a site, written from the topic table (topic_table.hpp): the
// governance (what every topic requires) and one permissions document per identity (which
// topics its role may publish and subscribe to). Signing them is the security command's job
// (`coteach security`, docs/deployment.md); this is pure text, so it is unit-tested as such.
#include <optional>
#include <string>

#include "coteach/dds/topic_table.hpp"

namespace coteach::dds {

/// The site's governance (OMG DDS Security 1.1, §9.4.1.2), for every domain 0..232:
/// unauthenticated participants are refused, joining needs permissions, discovery and
/// liveliness are encrypted, every topic of the table is read- and write-access-controlled,
/// and its protection (payload and metadata AES-GCM encryption) is the table's. Any other topic
/// name is access-controlled too, so no permissions document (default DENY) allows it.
std::string governance_xml();

/// "CN=<common_name>,O=<organization>": the RFC 2253 form of the subject `openssl req -subj
/// /O=<organization>/CN=<common_name>` writes, which the permissions must repeat exactly.
/// Throws std::invalid_argument for characters RFC 2253 would escape (",+\"\\<>;=/") or an
/// empty name.
std::string subject_name(const std::string& common_name, const std::string& organization);

/// One grant for `subject`, valid from `not_before` to `not_after` (both "YYYY-MM-DDTHH:MM:SS",
/// UTC): join every domain 0..232, publish and subscribe exactly the topics the table gives
/// `role`, default DENY. No role (a discovery server) joins and grants no topic at all.
std::string permissions_xml(const std::string& grant_name, const std::string& subject,
                            std::optional<Role> role, const std::string& not_before,
                            const std::string& not_after);

}  // namespace coteach::dds
