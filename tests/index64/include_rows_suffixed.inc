# included by include_suffixed.cfg: beyond 32 bits with the L suffix
  rows = 5000000000L;
