# included by include_wide.cfg inside its robots group
@include "tests/index64/include_rows_wide.inc"
