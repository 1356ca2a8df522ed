planner:
  pso:
    swarm_size: 2.5
