# included by include_robots.inc: beyond 32 bits, no L suffix
  rows = 5000000000;
