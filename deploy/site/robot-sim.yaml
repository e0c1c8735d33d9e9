# Host 'robot' (10.20.0.11): coteach-sim standing in for the robot (replays demonstrations).
name: sim
network:
  domain: 42
  mode: site                    # explicit: the default never leaves 127.0.0.1
  interfaces: [10.20.0.11]        # this host's address on the site network only
  initial_peers: [10.20.0.2, 10.20.0.30, 10.20.0.11]   # server, cab, robot (unicast only)
  # An unsecured site (security: off) may use the discovery servers instead:
  #   discovery_servers: [10.20.0.2:11811, 10.20.0.2:11812]   # coteach-discovery@0 and @1
  security:                     # required in site mode (docs/deployment.md, "Security")
    dir: /etc/coteach/security  # this host's copy: the CAs' certificates, the governance and
                                # its own identity (cert, key, permissions); identity = name
robot: robots/excavator.yaml   # relative to this file: /etc/coteach/robots/
loop: true
