# The configuration of `wardfleet serve` (the systemd unit wardfleet-serve runs
# `wardfleet serve --config /etc/wardfleet/serve.yaml`). Every key is optional: a key left out
# keeps its built-in default, and a flag given on the command line overrides the key. Unknown keys
# are errors. Relative paths are taken from this file's folder. Check an edited file with
#   wardfleet serve --config /etc/wardfleet/serve.yaml --check
# The format: /usr/share/doc/wardfleet/cli.md, "The configuration file".

# The DDS domain id the robots, ISNs and staff tools use, in [0, 232].
domain: 0

# The facility (docs: facility-format.md). Left out: the built-in ward.
# facility: /usr/share/wardfleet/facilities/default_ward.yaml

# The durable job store (SQLite). Back it up while the server runs with
#   wardfleet backup /var/backups/wardfleet-jobs-$(date +%F).sqlite --config /etc/wardfleet/serve.yaml
store: /var/lib/wardfleet/jobs.sqlite

# Solver threads for the robots' controllers; 0: one per core.
threads: 0

# trace, debug, info, warn, error, critical or off. The log goes to the journal
# (journalctl -u wardfleet-serve).
log_level: info

# Where each robot parks between jobs (ROBOT: PLACE); a robot without one takes the nearest free
# parking or charger place an ISN sees.
# homes:
#   bed_1: parking_01
#   cart_1: charger_01

# s to wait after a restart for the robots of unfinished jobs before resuming them without them.
# recover_wait: 10

# m/s: the speed limit where an ISN has gone silent (a blind area).
# blind_speed: 0.3

# The run's figures, written as JSON when the server stops.
# stats: /var/lib/wardfleet/stats.json

# true: a bed or cart with alike modules at both ends leads with its rear where that route is
# quicker (a bed drives out of a dead end foot first). Off by default in serve: the front always
# leads (the paper's robot); docs: fleet.md, "Either end leading".
# either_end_leads: false
