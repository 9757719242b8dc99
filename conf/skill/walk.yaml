clip: walk
