import math, random
import os; exec(open(os.path.join(os.path.dirname(os.path.abspath(__file__)), 'est.py')).read().split("report([0.316735")[0])
def frames(q):
    T=[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]; Z=[];O=[]
    for i in range(6):
        Z.append([T[0][2],T[1][2],T[2][2]]); O.append([T[0][3],T[1][3],T[2][3]])
        ct,st,ca,sa=math.cos(q[i]),math.sin(q[i]),math.cos(al[i]),math.sin(al[i])
        T=mm(T,[[ct,-st*ca,st*sa,a[i]*ct],[st,ct*ca,-ct*sa,a[i]*st],[0,sa,ca,d[i]],[0,0,0,1]])
    return Z,O,[T[0][3],T[1][3],T[2][3]]
def cr(u,v): return [u[1]*v[2]-u[2]*v[1],u[2]*v[0]-u[0]*v[2],u[0]*v[1]-u[1]*v[0]]
def Jcols(q):
    Z,O,p=frames(q); return Z,[cr(Z[j],[p[r]-O[j][r] for r in range(3)]) for j in range(6)]
def hess(q,i,j):
    i,j=min(i,j),max(i,j); Z,J=Jcols(q); return cr(Z[i],J[j])
def third(q,i,j,k):
    i,j,k=sorted((i,j,k)); Z,J=Jcols(q); return cr(Z[i],cr(Z[j],J[k]))
random.seed(1); err=0
for t in range(3):
    q=[random.uniform(-2,2) for _ in range(6)]
    for i in range(6):
        for j in range(6):
            for k in range(6):
                E=1e-5; qp=list(q);qm=list(q);qp[i]+=E;qm[i]-=E
                fd=[(x-y)/(2*E) for x,y in zip(hess(qp,j,k),hess(qm,j,k))]
                an=third(q,i,j,k); err=max(err,max(abs(x-y) for x,y in zip(fd,an)))
print("third-derivative formula max abs err",err)
# grad h formula
q=[0.3,-1.0,-1.2,0.6,-0.8,0]
Z,Jc=Jcols(q); J=[[Jc[j][r] for j in range(6)] for r in range(3)]
M=gram(J); hv=det3(M)/e2(M); Mi=inv3(M); M2=mm(Mi,Mi); N=mm(M2,J)
g=[2*hv*hv*sum(N[r][jj]*hess(q,i,jj)[r] for r in range(3) for jj in range(6)) for i in range(6)]
E=1e-5
fd=[(h([q[k]+(E if k==j else 0) for k in range(6)])-h([q[k]-(E if k==j else 0) for k in range(6)]))/(2*E) for j in range(6)]
print("grad h analytic",[round(x,6) for x in g]); print("grad h FD      ",[round(x,6) for x in fd])
ev=eig3(M); print("h",hv,"1/tr(M^-1)",1/(Mi[0][0]+Mi[1][1]+Mi[2][2]),"lam",ev)
