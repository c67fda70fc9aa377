// A source outside every stage folder.
