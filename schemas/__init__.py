"""usdmorph's USD schema files (schema.usda, generatedSchema.usda, plugInfo.json).

Installed as the ``usdmorph.schemas`` package so the plugin is found in every install."""
