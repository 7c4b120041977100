"""Rebuilds coll_d_ordino.csv: python3 extract.py andorra.osm.gz N42E001.hgt coll_d_ordino.csv
(the inputs from graphhopper/graphhopper core/files, see README.md)."""
import bisect, gzip, math, struct, sys, xml.etree.ElementTree as ET
t = ET.parse(gzip.open(sys.argv[1])); r=t.getroot()
nodes = {n.get('id'):(float(n.get('lat')),float(n.get('lon'))) for n in r.iter('node')}
for w in r.iter('way'):
    tags={x.get('k'):x.get('v') for x in w.iter('tag')}
    if tags.get('name')=="Carretera Coll d'Ordino":
        way=w; wtags=tags
nds=[x.get('ref') for x in way.iter('nd')]
print('way', way.get('id'), way.get('version'), way.get('timestamp'), wtags)
data=open(sys.argv[2],'rb').read(); N=1201
def h(i,j): return struct.unpack('>h',data[2*(i*N+j):2*(i*N+j)+2])[0]
def z(lat,lon):
    # row 0 = north edge (lat 43), col 0 = west edge (lon 1)
    fr=(43.0-lat)*(N-1); fc=(lon-1.0)*(N-1)
    i=int(fr); j=int(fc); a=fr-i; b=fc-j
    v=[h(i,j),h(i,j+1),h(i+1,j),h(i+1,j+1)]
    assert all(x>-1000 for x in v)
    return (1-a)*((1-b)*v[0]+b*v[1])+a*((1-b)*v[2]+b*v[3])
rows=[(n,)+nodes[n]+(z(*nodes[n]),) for n in nds]
def xy(lat,lon): return (lon*math.cos(math.radians(42.55))*111320, lat*110574)
p=[xy(r[1],r[2]) for r in rows]
L=sum(math.dist(p[i],p[i+1]) for i in range(len(p)-1))
print('nodes',len(rows),'len',L,'z',rows[0][3],rows[-1][3],min(r[3] for r in rows),max(r[3] for r in rows))
rad=[]
for i in range(1,len(p)-1):
    a,b,c=p[i-1],p[i],p[i+1]
    ab,bc,ca=math.dist(a,b),math.dist(b,c),math.dist(c,a)
    cr=abs((b[0]-a[0])*(c[1]-a[1])-(b[1]-a[1])*(c[0]-a[0]))
    if cr>1e-9: rad.append(ab*bc*ca/(2*cr))
print('min 3pt radii', sorted(rad)[:10])
seg=[math.dist(p[i],p[i+1]) for i in range(len(p)-1)]
print('seg', min(seg), max(seg))
# The road's height: the DEM along the way, Gaussian-smoothed in chainage
# (sigma 150 m). SRTM's 90 m cells on a mountainside give node-to-node
# grades of -42..+70 %; a road's grade changes over hundreds of metres.
SIGMA = 150.0
ch = [0.0]
for i in range(len(p) - 1):
    ch.append(ch[-1] + math.dist(p[i], p[i + 1]))
def z_lin(t):
    i = min(max(bisect.bisect_right(ch, t) - 1, 0), len(ch) - 2)
    w = (t - ch[i]) / (ch[i + 1] - ch[i])
    return rows[i][3] + w * (rows[i + 1][3] - rows[i][3])
dense = [z_lin(k) for k in range(int(ch[-1]) + 1)]
def z_smooth(t):
    num = den = 0.0
    for k in range(max(0, int(t - 3 * SIGMA)), min(len(dense), int(t + 3 * SIGMA) + 1)):
        w = math.exp(-0.5 * ((k - t) / SIGMA) ** 2)
        num += w * dense[k]
        den += w
    return num / den
with open(sys.argv[3], 'w') as f:
    f.write('node_id,lat_deg,lon_deg,z_srtm_m,z_road_m\n')
    for r, t in zip(rows, ch):
        f.write('%s,%.7f,%.7f,%.1f,%.1f\n' % (r + (z_smooth(t),)))
