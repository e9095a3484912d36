"""`prahv reproduce`: the whole paper from one command, with a Markdown/HTML report."""
