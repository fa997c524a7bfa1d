//! Where a run's pages go: the results folder the three tools share, each owning its entries
//! and replacing them as a whole ([`folder`]), and `--check`, which compares a run written
//! elsewhere with the committed folder ([`check`]). The top layer below the commands.

pub mod check;
pub mod folder;
