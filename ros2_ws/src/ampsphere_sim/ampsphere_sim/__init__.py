"""Physics model of the amphibious spherical robot (pure Python core) and its dynamics node."""
