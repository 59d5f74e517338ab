// Placeholder: the spec validator (written next).
