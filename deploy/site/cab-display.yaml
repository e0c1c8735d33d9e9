# Host 'cab' (10.20.0.30): the operator display (page on the cab's own screen).
name: display
network:
  domain: 42
  mode: site                    # explicit: the default never leaves 127.0.0.1
  interfaces: [10.20.0.30]        # this host's address on the site network only
  discovery_servers: [10.20.0.2:11811, 10.20.0.2:11812]   # coteach-discovery@0 and @1
robot: robots/excavator.yaml   # relative to this file: /etc/coteach/robots/
http_bind: 127.0.0.1
