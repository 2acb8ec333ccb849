"""The method families behind one interface (`wlcli.learning.Family`): fixed programs and tabular
methods here, the full-space methods in `wlcli.families.fullspace`."""
