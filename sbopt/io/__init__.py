"""Reading the user's files: span, problem, sweep and line (span list) files, parsed and
validated with messages that name the key and the fix; the catalogues as datasheet tables."""
