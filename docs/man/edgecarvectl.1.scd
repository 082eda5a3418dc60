edgecarvectl(1) "edgecarve @PROJECT_VERSION@"

# NAME

edgecarvectl - query a running edgecarved mapping daemon

# SYNOPSIS

*edgecarvectl* [*--socket* _PATH_] [*--json*] [*-x* _SECONDS_] _COMMAND_ [_COMMAND OPTIONS_]

*edgecarvectl* _COMMAND_ *--help*

# DESCRIPTION

*edgecarvectl* connects to the query socket of *edgecarved*(8), sends one
request and prints the answer. By default it prints a readable summary;
*--json* prints the daemon's replies unchanged, one JSON object per line,
for scripts.

Querying the socket of the service needs membership of the group
*edgecarve-clients* (or root).

# COMMANDS

*status*
	One screen: the daemon's state (starting, running, finished, stopping)
	and uptime, the source, frames processed, the time of the last frame,
	the map's vertices, triangles and retired chunks, its world frame and
	geodetic origin, the last snapshot and, for live sources, the counters
	of each input.

*stats*
	Every counter of the daemon, one line per group: frames (delivered,
	processed, dropped by cause), stage times in milliseconds, queues, map,
	server, budget, snapshots, watchdog.

*mesh* *-o* _FILE_ [*--center* _X,Y,Z_ *--radius* _R_]
	Write the live map as binary little-endian PLY to _FILE_ (*-* for
	standard output) and a summary to standard error: the whole map,
	streamed by the daemon whatever its size. With *--center* and
	*--radius*, only the triangles within _R_ metres of that point of the
	world frame (a part must fit the daemon's *server.max_mesh_bytes*).

*changes* [*--since* _VERSION_]
	What changed in the map since map version _VERSION_ (default 0, the
	whole map): one line per frozen chunk added since then (its id,
	vertices, triangles), the live part if it changed, the newest camera
	pose, and a summary with the version to pass next time. *--json*
	prints the CHANGES header. edgecarve-foxglove uses the same request.

*snapshot*
	Ask the daemon to write a snapshot now (into its state directory).

*watch* [*-n* _COUNT_]
	Print a line for each snapshot the daemon writes, until _COUNT_ of
	them or *-x* _SECONDS_.

*export* *-o* _FILE_ [*--state-dir* _DIR_] [*--map* _N_] [*--run* _N_]
	Write the whole map of a state directory (every run's frozen tiles and
	last live snapshot) as one binary PLY in the map's frame, offline: no
	daemon is needed.

*help* [_COMMAND_]
	The overview, or the help of one command (the same as _COMMAND_
	*--help*).

# OPTIONS

*--socket* _PATH_
	The daemon's socket. Default: *$EDGECARVE_SOCKET*, else
	_/run/edgecarve.sock_, the socket of *edgecarved.socket*.

*--json*
	Print the replies as JSON lines: STATUS, STATS, SNAPSHOT_REQUEST,
	the MESH header (on standard error) and the events of *watch*.

*-x* _SECONDS_
	Give up after _SECONDS_ waiting for the daemon (default 30); for
	*watch*, stop after _SECONDS_.

*-h*, *--help*
	The overview, or with a command that command's help.

# ENVIRONMENT

*EDGECARVE_SOCKET*
	The socket used when *--socket* is not given.

# EXIT STATUS

*0*
	Success.

*1*
	The daemon answered with an error, or could not be reached.

*2*
	A usage error.

# EXAMPLES

```
edgecarvectl status
edgecarvectl --json status | jq .mesh.triangles
edgecarvectl mesh -o map.ply
edgecarvectl mesh --center 10,0,0 --radius 30 -o part.ply
edgecarvectl watch -n 3 -x 60
```

# SEE ALSO

*edgecarved*(8), *edgecarved.yaml*(5)
