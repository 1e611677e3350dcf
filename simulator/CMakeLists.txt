# simulator/: swarm-world (arrives with issue [2])
