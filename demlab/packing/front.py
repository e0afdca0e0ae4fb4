def pack_front(req):
    raise NotImplementedError
