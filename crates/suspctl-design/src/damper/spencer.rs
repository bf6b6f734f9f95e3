//! Placeholder: the Spencer MR damper lands from its branch.
