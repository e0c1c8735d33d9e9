# Host 'server' (10.20.0.2): the trainer; versions go to its state directory.
name: trainer
network:
  domain: 42
  mode: site                    # explicit: the default never leaves 127.0.0.1
  interfaces: [10.20.0.2]        # this host's address on the site network only
  discovery_servers: [10.20.0.2:11811, 10.20.0.2:11812]   # coteach-discovery@0 and @1
model_store: /var/lib/coteach/trainer/policies
