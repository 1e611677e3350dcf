# agent/: swarm-agent (arrives with issue [3])
