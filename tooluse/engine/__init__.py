"""The engine layer: samplers of the decision variables (and, later, the constraint graph and
the engines that solve it)."""
