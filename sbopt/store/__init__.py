"""Storage that never loses finished work: atomic writes, file locks, and run folders (a
manifest with Parquet and CSV tables) written by staging and renaming."""
