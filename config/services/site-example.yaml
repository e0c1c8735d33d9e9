# Example of a service opened to a site network (docs/deployment.md). Only the network section
# differs from the loopback files; copy it into the service's configuration.
name: policy_server
network:
  domain: 42
  mode: site                   # explicit: the default never leaves 127.0.0.1
  interfaces: [10.20.0.15]     # this machine's address on the robot network only
  # Unicast discovery: every host of the site (no multicast). A secured site discovers this
  # way; Fast DDS 2.9 cannot authenticate through a discovery server.
  initial_peers: [10.20.0.2, 10.20.0.11, 10.20.0.15]
  # An unsecured site (security: off) may use two redundant discovery servers instead (the
  # k-th runs as fast-discovery-server -i k):
  #   -i 0 -l 10.20.0.2 -p 11811   and   -i 1 -l 10.20.0.3 -p 11812
  # discovery_servers: [10.20.0.2:11811, 10.20.0.3:11812]
  shm: false
  # Required in site mode: the site's security directory (coteach security init, then
  # coteach security issue policy_server --dir ...); the identity defaults to the name.
  # `security: off` runs unsecured, which the log and the status report.
  security:
    dir: /etc/coteach/security
    identity: policy_server
robot: ../robots/excavator.yaml
model_store: /var/lib/coteach/models
