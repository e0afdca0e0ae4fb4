def pack_voronoi(req):
    raise NotImplementedError
