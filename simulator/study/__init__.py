"""The seed paper's 27-condition study (Table III): conditions, the parallel run, figures
and the Markdown report."""
