# The character's own walk clip (conf/character/<name>.yaml, `skills:`).
name: walk
