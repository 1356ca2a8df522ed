crane:
  rail_min_m: 2
  rail_max_m: 1
