ir:
  downward_pair: maybe
  fuse_switch_m: [1]
