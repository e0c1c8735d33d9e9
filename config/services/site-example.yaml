# Example of a service opened to a site network (docs/deployment.md). Only the network section
# differs from the loopback files; copy it into the service's configuration.
name: policy_server
network:
  domain: 42
  mode: site                   # explicit: the default never leaves 127.0.0.1
  interfaces: [10.20.0.15]     # this machine's address on the robot network only
  initial_peers: []            # unicast peers, e.g. [10.20.0.11, 10.20.0.12]
  # Two redundant discovery servers; the k-th runs as fast-discovery-server -i k:
  #   -i 0 -l 10.20.0.2 -p 11811   and   -i 1 -l 10.20.0.3 -p 11812
  discovery_servers: [10.20.0.2:11811, 10.20.0.3:11812]
  shm: false
robot: ../robots/excavator.yaml
model_store: /var/lib/coteach/models
