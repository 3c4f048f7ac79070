"""A lab section: grading, feedback pages, practice sets, notebook exercises, the report and its HTML."""
